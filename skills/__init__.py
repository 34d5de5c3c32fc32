"""The skills plugin library of skiros (registered through the ``skiros`` entry-point group)."""
