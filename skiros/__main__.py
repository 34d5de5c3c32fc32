"""``python -m skiros`` runs the command line."""

from skiros.cli import main

main()
