"""Coverage-guided fuzz targets (atheris), one module per target, and their corpus (``corpus/``).

``make fuzz`` runs every target for a time budget and prints inputs tried and failures; ``tests/fuzz``
replays the corpus through every target in the default test run (without atheris).
"""
