"""The README tutorial plugin, installed as its own package outside the repository, is
discovered through its entry point and its skill runs — from Python and from a task file."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from tests.conftest import KITTING_LAB


def test_tutorial_plugin_installed_elsewhere_is_discovered_and_runs(tutorial_plugin_site: Path, tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        from skiros.plugins import ontology_files, plugin_manager
        from skiros.skill import SimClock, SkillManager, skill
        from skiros.world import WorldModel

        pm = plugin_manager()
        names = {{pm.get_name(p) for p in pm.get_plugins()}}
        assert "tutorial" in names, names
        wm = WorldModel.from_scene({str(KITTING_LAB)!r}, ontologies=ontology_files(pm))
        manager = SkillManager(wm, robot=":robot", clock=SimClock())
        manager.load_plugins(pm)
        run = manager.run(skill("tut:Inspect", container=":pallet"))
        inspected = [p for p in wm.children_of(":pallet") if wm.property(p, "skiros:description") == "inspected"]
        print(run.status.value, len(inspected), wm.ns.compact(inspected[0]))
        """
    )
    env = dict(os.environ, PYTHONPATH=str(tutorial_plugin_site))
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["success", "1", ":alternator_1"]


def test_tutorial_plugin_runs_from_a_task_file(tutorial_plugin_site: Path, tmp_path: Path) -> None:
    task = tmp_path / "inspect.yaml"
    task.write_text(
        f"name: inspect a part\nscene: {KITTING_LAB}\nrobot: ':robot'\n"
        "sequence:\n  - skill: tut:Inspect\n    params: {container: ':pallet'}\n"
    )
    skiros = Path(sys.executable).parent / "skiros"
    env = dict(os.environ, PYTHONPATH=str(tutorial_plugin_site))
    result = subprocess.run(
        [str(skiros), "run", str(task), "--trace", str(tmp_path / "trace.jsonl")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "inspected :alternator_1" in result.stdout
    assert (tmp_path / "trace.jsonl").exists()
