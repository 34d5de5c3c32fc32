"""Common skills that need no simulator: wait, log, set/clear relation, world-model pick and place."""

from pathlib import Path

ONTOLOGY = Path(__file__).with_name("common.owl")
