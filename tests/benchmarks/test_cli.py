"""``skiros bench …`` on bad options and inputs: ``error: …`` saying what, exit code 2, no traceback
and no JSON written (the benches themselves: test_metric_names.py and a test file each)."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.cli import parse_ints
from benchmarks.common import BenchError

CASES = [
    (("wm", "--repeats", "0"), "error: --repeats must be at least 1, got 0"),
    (("wm", "--sizes", "50"), "error: world size 50 is too small: use at least 100 elements"),
    (("wm", "--sizes", "1k"), "error: --sizes: '1k' is not a whole number"),
    (("wm", "--sizes", ","), "error: --sizes names no world size"),
    (("bt", "--conditions", "0"), "error: condition counts must be between 1 and 20, got 0"),
    (("planning", "--repeats", "0"), "error: --repeats must be at least 1, got 0"),
    (("planning", "--sizes", "0"), "error: --sizes must be part counts of at least 1, got 0"),
    (("truss", "--situations", "9"), "error: unknown situations 9 (situations: 1, 2.1, 2.2, 2.3, 3.1, 3.2, 3.3)"),
    (("truss", "--tests", "0", "--situations", "1"), "error: --tests must be ≥ 1, got 0"),
    (("truss", "--realism", "dusk"), "error: --realism: dusk (levels: clean, realistic)"),
    (("truss", "--tests", "1", "--trusses", "4"), "the simulated plant has 4 trusses but the scene's plant expects 3"),
    (("truss", "--tests", "1", "--scene", "kitting_lab.ttl"), "--scene kitting_lab.ttl: needs a gh:Plant"),
    (("truss", "--tomatoes", "5"), "error: --tomatoes: give LOW,HIGH"),
    (("kitting", "--scene", "nowhere.ttl"), "scene: no scene 'nowhere.ttl'"),
    (("detection", "--frames", "0"), "error: --frames must be at least 1, got 0"),
    (("detection", "--frames", "1", "--camera", "nope"), "no camera 'nope' (cameras: camera_kit, camera_left"),
    (("detection", "--scene", "greenhouse_3truss.ttl"), "greenhouse_3truss.ttl: no kit:Pallet to load parts on"),
    (("faults", "--faults", "slip_once,slip_twice"), "error: --faults: unknown slip_twice (faults: black_frame_once"),
]


@pytest.mark.parametrize(("args", "message"), CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_exits_2_saying_what(run, tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    out = tmp_path / "m.json"
    code, _, err = run("bench", *args, "--json", out)
    assert code == 2, err
    assert message in err
    assert "Traceback" not in err
    assert not out.exists()


def test_parse_ints() -> None:
    assert parse_ints("10, 100,,1000", "--sizes") == [10, 100, 1000]
    assert parse_ints("", "--sizes") == []
    with pytest.raises(BenchError, match=r"--conditions: '2\.5' is not a whole number"):
        parse_ints("5,2.5", "--conditions")
