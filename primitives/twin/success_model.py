"""The Gaussian-process success classifier of seed 004 (Eq. 3.10–3.12).

A candidate placement is a tool (or object) pose (t, q); its feature is
φ(t, q) = [(α_t / l_t) tᵀ, (1 / l_r) r(q)ᵀ]ᵀ with r(q) the axis-angle vector of q taken with
w ≥ 0 (q ≡ −q), l_t = 1 m, l_r = 10° and α_t = 0.2, so rotation weighs more than translation
(the interaction area already fixes where). A scikit-learn ``GaussianProcessClassifier``
(Laplace approximation) with a constant × RBF kernel is fitted on the checker's labels; its
initial length scale is chosen by a small grid search with stratified K-fold cross-validation.
The predicted probabilities rank the candidates (Eq. 3.12).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import RBF, ConstantKernel
from sklearn.model_selection import StratifiedKFold, cross_val_score

L_T = 1.0
L_R = math.radians(10.0)
ALPHA_T = 0.2


def phi(t: np.ndarray, q: np.ndarray, *, l_t: float = L_T, l_r: float = L_R, alpha_t: float = ALPHA_T) -> np.ndarray:
    """Eq. 3.10 for one pose or a batch: translations (…, 3), quaternions (…, 4) as (x, y, z, w)."""
    t = np.atleast_2d(np.asarray(t, dtype=float))
    q = np.atleast_2d(np.asarray(q, dtype=float)).copy()
    q[q[:, 3] < 0] *= -1  # antipodal identification: w ≥ 0
    r = Rotation.from_quat(q).as_rotvec()
    return np.hstack([(alpha_t / l_t) * t, r / l_r])


@dataclass
class SuccessModel:
    """Success probabilities of candidates from the checker's labels."""

    length_scales: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)
    seed: int = 0

    def fit_predict(self, features: np.ndarray, labels: np.ndarray, query: np.ndarray | None = None) -> np.ndarray:
        """Fit on (features, labels) and return P(y = 1) for ``query`` (default: the features).

        With a single class among the labels no classifier can be fitted; the labels are then
        the probabilities (all 0 or all 1), as the thesis' ranking would have it."""
        labels = np.asarray(labels, dtype=int)
        query = features if query is None else query
        if len(np.unique(labels)) < 2:
            return np.full(len(query), float(labels[0]) if len(labels) else 0.0)
        best = self._initial_length_scale(features, labels)
        kernel = ConstantKernel(1.0, (1e-2, 1e2)) * RBF(best, (1e-2, 1e2))
        model = GaussianProcessClassifier(kernel, random_state=self.seed, n_restarts_optimizer=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            model.fit(features, labels)
        return model.predict_proba(query)[:, 1]

    def _initial_length_scale(self, features: np.ndarray, labels: np.ndarray) -> float:
        folds = min(3, int(np.bincount(labels).min()))
        if folds < 2:
            return 1.0
        cv = StratifiedKFold(folds, shuffle=True, random_state=self.seed)
        scores = []
        for ell in self.length_scales:
            model = GaussianProcessClassifier(ConstantKernel(1.0, "fixed") * RBF(ell, "fixed"), random_state=self.seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                scores.append(float(np.mean(cross_val_score(model, features, labels, cv=cv))))
        return float(self.length_scales[int(np.argmax(scores))])


__all__ = ["ALPHA_T", "L_R", "L_T", "SuccessModel", "phi"]
