"""tabletop:PlaceBySimulation run as a task: an instruction it cannot read fails at once, saying
where; a whole banana run succeeds (slow)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from skiros.cli import app

REPO = Path(__file__).resolve().parents[3]


def _task(tmp_path: Path, instruction: str) -> Path:
    path = tmp_path / "twin.yaml"
    path.write_text(
        f"""name: twin test
scene: {REPO / "ontology" / "scenes" / "tabletop.ttl"}
robot: ":robot"
simulation: {{backend: tabletop}}
sequence:
  - skill: tabletop:PlaceBySimulation
    params: {{instruction: "{instruction}"}}
"""
    )
    return path


def test_an_unreadable_instruction_fails_saying_where(tmp_path):
    result = CliRunner().invoke(app, ["run", str(_task(tmp_path, "put the banana beneath the basket"))])
    assert result.exit_code == 1, result.output
    assert "cannot read the instruction at column 16" in " ".join(result.output.split())
    assert "Traceback" not in result.output


@pytest.mark.slow
def test_the_banana_task_runs(tmp_path):
    result = CliRunner().invoke(app, ["run", str(REPO / "tasks" / "twin_banana.yaml"), "--seed", "3"])
    assert result.exit_code == 0, result.output
    assert "executed candidate" in result.output
