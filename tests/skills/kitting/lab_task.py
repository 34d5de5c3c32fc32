"""The kitting tests' task file: ``tasks/kitting_lab.yaml`` on the experiment's scene, with the
pallet a test asks for."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from tests.conftest import REPO


def write_lab_task(
    folder: Path, pallet_load: list[dict[str, Any]], *, max_cycles: int | None = None, snapshot: bool = True
) -> Path:
    """``folder/kitting.yaml``: the lab task with ``pallet_load`` on its pallet; ``max_cycles``
    bounds the clearing, ``snapshot=False`` leaves out the kit's snapshot after it."""
    task = yaml.safe_load((REPO / "tasks" / "kitting_lab.yaml").read_text())
    task["scene"] = str(REPO / "ontology" / "scenes" / "kitting_experiment.ttl")
    task["simulation"]["pallet_load"] = pallet_load
    if not snapshot:
        task["sequence"] = task["sequence"][:1]
    if max_cycles is not None:
        task["sequence"][0]["params"]["max_cycles"] = max_cycles
    path = folder / "kitting.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path
