"""Benchmarks behind ``skiros bench ...``: each prints its table beside a baseline and writes JSON."""
