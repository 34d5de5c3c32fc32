"""The kitting tests run in their own folder (``tmp_path``: traces, ``out/kitting_box.png``), with
the trajectory library and the part models in folders all of them share: those are built once
per test session, not once per test (a function of the scene and the part, not of the test)."""

from __future__ import annotations

from pathlib import Path

import pytest

#: the folders of ``out/`` that hold what is built once: the library, the surfel models
SHARED = ("motion_library", "part_models")


@pytest.fixture(scope="session")
def kitting_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("kitting_cache")


@pytest.fixture(autouse=True)
def in_test_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, kitting_cache: Path) -> Path:
    """Each test in ``tmp_path``, its ``out/motion_library`` and ``out/part_models`` shared."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    for name in SHARED:
        (kitting_cache / name).mkdir(exist_ok=True)
        (out / name).symlink_to(kitting_cache / name, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    return tmp_path
