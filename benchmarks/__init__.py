"""Benchmarks that drive whole experiments (a harness above every layer: they may read simulator ground truth)."""
