"""``skiros bench kitting`` on one's own parts: the pallet of each run from a task file
(``--task``: its scene and ``simulation: pallet_load:``) or from ``--load``/``--wrong``."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.common import BenchError
from benchmarks.kitting import pallet_load_of, parse_load

TASKS = Path(__file__).parents[2] / "tasks"


def test_a_task_file_gives_the_scene_and_the_pallet_load() -> None:
    scene, load = pallet_load_of(TASKS / "kitting_lab.yaml")
    assert scene.endswith("ontology/scenes/kitting_experiment.ttl")
    assert load == [
        {"template": "kit:alternator_model", "count": 3, "right": True},
        {"template": "kit:compressor_model", "count": 1, "right": False},
    ]


def test_load_options_are_template_count_pairs() -> None:
    assert parse_load(["kit:alternator_model=4", "kit:x_model"], right=True, option="--load") == [
        {"template": "kit:alternator_model", "count": 4, "right": True},
        {"template": "kit:x_model", "count": 1, "right": True},
    ]
    for bad, words in (
        ("=3", "give TEMPLATE=COUNT"),
        ("kit:a=x", "'x' is not a whole number"),
        ("kit:a=0", "at least 1"),
    ):
        with pytest.raises(BenchError, match=words):
            parse_load([bad], right=False, option="--wrong")


def test_a_task_without_a_pallet_load_is_refused(tmp_path: Path) -> None:
    with pytest.raises(BenchError, match="has no simulation: pallet_load:"):
        pallet_load_of(TASKS / "wm_pick_place.yaml")


@pytest.mark.slow
def test_the_experiment_runs_on_the_pallet_a_task_file_gives(run, tmp_path: Path) -> None:
    import json

    task = tmp_path / "my_pallet.yaml"
    task.write_text(
        (TASKS / "kitting_lab.yaml")
        .read_text()
        .replace(
            "scene: kitting_experiment.ttl", f"scene: {TASKS.parent / 'ontology' / 'scenes' / 'kitting_experiment.ttl'}"
        )
        .replace('{template: "kit:alternator_model", count: 3}', '{template: "kit:alternator_model", count: 1}')
    )
    out = tmp_path / "metrics.json"
    code, printed, err = run("bench", "kitting", "--runs", "1", "--task", task, "--no-peers", "--json", out)
    assert code == 0, err
    assert "1 runs of 1 right + 1 wrong parts" in printed
    metrics = json.loads(out.read_text())["metrics"]
    assert metrics["wrong_total"] == 1.0 and metrics["parts_kitted"] <= 1.0
