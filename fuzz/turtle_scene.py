"""Fuzz target: Turtle scenes (a file through :func:`~skiros.world.scene_io.load_scene`)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from fuzz.harness import Check, Target, fuzz, refused

NAME = "fuzz_scene.ttl"


def setup() -> Check:
    from skiros.world.ontology import OntologyCatalog
    from skiros.world.scene_io import load_scene

    path = Path(tempfile.mkdtemp(prefix="skiros-fuzz-")) / NAME
    catalog = OntologyCatalog()

    def check(data: bytes) -> None:
        path.write_bytes(data)
        try:
            load_scene(path, catalog=catalog)
        except Exception as exc:
            refused(exc, NAME)

    return check


TARGET = Target("turtle_scene", setup)

if __name__ == "__main__":
    fuzz(TARGET)
