"""Small navigation models, trained once per session into a temporary folder (training towns only)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def nav_models(tmp_path_factory):
    from benchmarks.navigation_training import train_models

    folder = tmp_path_factory.mktemp("nav_models")
    train_models(folder, towns=3, per_town=5, relation_examples=800, seed=1)
    return folder
