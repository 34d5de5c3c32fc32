"""Entry point of the ``devices`` plugin library; its hooks arrive with issue [SIM]."""
