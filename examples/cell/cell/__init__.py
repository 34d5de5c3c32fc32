"""cell: a skiros skill plugin (its hooks are in :mod:`cell.plugin`)."""

from pathlib import Path

#: the namespace of the plugin's ontology: skill and property IRIs start with it
NS = "http://example.org/skiros/cell.owl#"
#: the plugin's ontology file: its classes, properties and skill descriptions
ONTOLOGY = Path(__file__).with_name("cell.owl")
