"""Simulate before you act (seed 004, Eq. 1.2) as a reusable capability.

    a* = argmax_{a ∈ A} E_{τ ∼ p_W(·|I, a)} [R(C, τ)]

Given candidate actions A, a *simulator* (the world model W: runs one candidate in the twin and
returns what it observes) and a *checker* (R: labels an observation success or failure), and
optionally a feature map for a success model, :func:`simulate_before_execute` simulates every
candidate, labels it, turns the labels into calibrated probabilities (the GP of
:mod:`primitives.twin.success_model`, or the labels themselves) and returns the candidates
ranked, best first. It knows nothing of grasps, baskets or PyBullet: a kitting placement, a
tabletop drop or anything else with a simulator and a checker uses it the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from primitives.twin.success_model import SuccessModel

A = TypeVar("A")
Obs = TypeVar("Obs")


@dataclass(frozen=True)
class Ranked(Generic[A, Obs]):
    """One candidate after simulation: its checker label, success probability and observation."""

    candidate: A
    index: int
    label: bool
    probability: float
    observation: Obs


def simulate_before_execute(
    candidates: Sequence[A],
    simulate: Callable[[A], Obs],
    check: Callable[[A, Obs], bool],
    *,
    features: Callable[[A], np.ndarray] | None = None,
    model: SuccessModel | None = None,
    score: Callable[[A, Obs], float] | None = None,
) -> list[Ranked[A, Obs]]:
    """Simulate each candidate, label its outcome with ``check``, rank by success probability.

    With ``features`` the probabilities come from a Gaussian-process classifier fitted on the
    labels (Eq. 3.10–3.12): candidates near successes rank above isolated successes, and ties
    between labels break by the model. Without, the probability is the label. ``score`` (say,
    the share of several simulations of a candidate that succeeded) orders candidates of one
    label before the probability does. Ties keep the candidates' order."""
    observations = [simulate(c) for c in candidates]
    labels = np.asarray([bool(check(c, o)) for c, o in zip(candidates, observations, strict=True)])
    if features is not None and len(candidates) > 0:
        x = np.vstack([features(c) for c in candidates])
        probabilities = (model or SuccessModel()).fit_predict(x, labels.astype(int))
    else:
        probabilities = labels.astype(float)
    ranked = [Ranked(c, i, bool(labels[i]), float(probabilities[i]), observations[i]) for i, c in enumerate(candidates)]
    scores = [score(r.candidate, r.observation) if score is not None else 0.0 for r in ranked]
    # successes first (the thesis prioritises what the checker accepted), then by the optional
    # robustness score (e.g. the share of perturbed simulations that succeeded), then by probability
    return sorted(ranked, key=lambda r: (not r.label, -scores[r.index], -r.probability, r.index))


__all__ = ["Ranked", "simulate_before_execute"]
