"""Closed-form 3 × 3 algebra over stacks of surfel covariances (registration and verification).

numpy's ``linalg.inv``, ``slogdet`` and stacked ``matmul`` call LAPACK / a generic loop per 3 × 3
matrix; for the thousands of surfel pairs of one E-step the closed forms below are several times
faster: the adjugate for inverses and determinants, and one (N, 9) × (9, 9) product with the
Kronecker matrix R ⊗ R for rotating covariances, since vec(R C Rᵀ) = (R ⊗ R) vec(C).
"""

from __future__ import annotations

import numpy as np


def _cofactors(cov: np.ndarray) -> tuple[np.ndarray, ...]:
    a, b, c = cov[:, 0, 0], cov[:, 0, 1], cov[:, 0, 2]
    d, e, f = cov[:, 1, 1], cov[:, 1, 2], cov[:, 2, 2]
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    det = a * c00 + b * c01 + c * c02
    return c00, c01, c02, c11, c12, c22, det


def inverse_and_logdet(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses and log-determinants of (N, 3, 3) symmetric positive-definite matrices, in closed
    form (the adjugate; several times faster than ``np.linalg.inv`` + ``slogdet`` for 3×3)."""
    c00, c01, c02, c11, c12, c22, det = _cofactors(cov)
    inv = np.empty_like(cov)
    inv[:, 0, 0], inv[:, 0, 1], inv[:, 0, 2] = c00, c01, c02
    inv[:, 1, 0], inv[:, 1, 1], inv[:, 1, 2] = c01, c11, c12
    inv[:, 2, 0], inv[:, 2, 1], inv[:, 2, 2] = c02, c12, c22
    inv /= det[:, None, None]
    return inv, np.log(det)


def log_determinants(cov: np.ndarray) -> np.ndarray:
    """Log-determinants of (N, 3, 3) symmetric positive-definite matrices (closed form)."""
    return np.log(_cofactors(cov)[-1])


def rotated_covariances(cov: np.ndarray, rot: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """R C Rᵀ for the covariances ``cov[rows]`` ((M, 3, 3) stack, ``rows`` indexing it): one
    (N, 9) × (9, 9) product, over the whole stack when it has fewer matrices than ``rows``
    (then gathered) and over the gathered ones otherwise."""
    kron = (rot[:, None, :, None] * rot[None, :, None, :]).reshape(9, 9).T  # = np.kron(rot, rot).T
    flat = cov.reshape(-1, 9)
    if len(flat) < len(rows):
        return np.take(flat @ kron, rows, axis=0).reshape(-1, 3, 3)
    return (np.take(flat, rows, axis=0) @ kron).reshape(-1, 3, 3)


__all__ = ["inverse_and_logdet", "log_determinants", "rotated_covariances"]
