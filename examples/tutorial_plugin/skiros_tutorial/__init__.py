"""The README tutorial: a first skiros skill plugin."""
