"""Entry point of the ``primitives`` plugin library; its hooks arrive with issue [SIM]."""
