"""The part meshes the surfel models are trained on: generated deterministically, shipped in
sync with the generator, and as large as the ontology's part templates say."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from primitives.perception.part_models import default_ontology, known_parts

MODELS = Path(__file__).resolve().parents[3] / "devices" / "sim" / "models"


@pytest.fixture(scope="module")
def make_parts():
    spec = importlib.util.spec_from_file_location("make_parts", MODELS / "make_parts.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generator_is_deterministic_and_matches_the_shipped_meshes(make_parts, tmp_path) -> None:
    first = make_parts.write_parts(tmp_path / "a")
    second = make_parts.write_parts(tmp_path / "b")
    assert set(first) == {"alternator", "alternator_b", "compressor"}
    for name, path in first.items():
        assert path.read_bytes() == second[name].read_bytes()
        assert path.read_bytes() == (MODELS / "parts" / f"{name}.obj").read_bytes(), f"run make_parts.py ({name})"


def test_meshes_are_centred_and_sized_as_the_templates() -> None:
    parts = known_parts(default_ontology())
    assert set(parts) >= {"alternator", "alternator_b", "compressor"}
    for name, spec in parts.items():
        v = np.array(
            [
                [float(x) for x in line.split()[1:4]]
                for line in spec.mesh.read_text().splitlines()
                if line.startswith("v ")
            ]
        )
        lo, hi = v.min(axis=0), v.max(axis=0)
        np.testing.assert_allclose((lo + hi) / 2, 0.0, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(hi - lo, spec.size, atol=5e-4, err_msg=name)


def test_similar_part_differs_from_the_right_one_by_centimetres(make_parts) -> None:
    a, _ = make_parts.centred(make_parts.alternator())
    b, _ = make_parts.centred(make_parts.alternator_b())
    # same body and height, a longer pulley end
    np.testing.assert_allclose(a.max(axis=0)[1:] - a.min(axis=0)[1:], b.max(axis=0)[1:] - b.min(axis=0)[1:], atol=1e-9)
    assert 0.004 <= (b[:, 0].max() - b[:, 0].min()) - (a[:, 0].max() - a[:, 0].min()) <= 0.03
