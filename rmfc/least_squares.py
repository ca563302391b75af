"""Weighted least squares for identification: one noise variance per row group (the
moment rows in N m, the force rows in N, which differ in units and noise), the
regressor's conditioning with the parameters it cannot tell apart named, and the
covariance of a function of the estimate.
"""

import numpy as np

_GROUPS = np.array([0, 0, 0, 1, 1, 1])  # row group of each wrench row: moment, force


def fit(A, y, names, max_condition):
    """Weighted least squares with one noise variance per row group (moment, force).

    Returns x, its covariance ``(A^T W A)^-1`` with ``W = 1/variance`` per group, the
    condition number of A with unit-norm columns, and each group's residual RMS.
    """
    cond = _require_observable(A, names, max_condition)
    groups = np.tile(_GROUPS, len(y) // 6)
    weights = np.ones(len(y))
    # Feasible GLS: the first pass is ordinary least squares; two reweightings settle
    # the variances (exactly one is needed when the groups share no parameter).
    for _ in range(3):
        x, cov = _weighted_solve(A, y, weights)
        residual = y - A @ x
        leverage = weights * np.einsum("ij,jk,ik->i", A, cov, A)
        variance = np.array([
            residual[groups == k] @ residual[groups == k]
            / max(np.sum(groups == k) - leverage[groups == k].sum(), 1.0)
            for k in (0, 1)
        ])
        weights = 1.0 / np.maximum(variance, 1e-30)[groups]  # floor: noise-free data
    x, cov = _weighted_solve(A, y, weights)
    rms = np.array([np.sqrt(np.mean((y - A @ x)[groups == k] ** 2)) for k in (0, 1)])
    return x, cov, cond, rms


def _weighted_solve(A, y, weights):
    s = np.sqrt(weights)
    x = np.linalg.lstsq(A * s[:, None], y * s, rcond=None)[0]
    return x, np.linalg.inv((A * weights[:, None]).T @ A)


def _require_observable(A, names, max_condition) -> float:
    """The condition number of A with unit-norm columns; refuses it above max_condition.

    Column scaling makes the number independent of units (kg against kg m^2 against N).
    """
    if A.shape[0] < A.shape[1]:
        raise ValueError(
            f"{A.shape[1]} unknowns need at least {A.shape[1]} equations, "
            f"got {A.shape[0]} ({A.shape[0] // 6} samples)"
        )
    norms = np.linalg.norm(A, axis=0)
    dead = [n for n, c in zip(names, norms) if c == 0]
    if dead:
        raise ValueError(f"unobservable: the data never excite {', '.join(dead)}")
    _, s, Vt = np.linalg.svd(A / norms, full_matrices=False)
    cond = s[0] / s[-1] if s[-1] > 0 else np.inf
    if cond <= max_condition:
        return cond
    weak = {  # the parameters that dominate each weak singular direction
        "(" + ", ".join(n for n, c in zip(names, v) if abs(c) > 0.3 * np.abs(v).max()) + ")"
        for v, sv in zip(Vt, s) if sv * max_condition < s[0]
    }
    raise ValueError(
        f"the regressor is ill-conditioned: condition number {cond:.3g} > {max_condition:.3g} "
        f"(columns scaled to unit norm); poorly observed combinations: {'; '.join(sorted(weak))}"
    )


def propagate(fn, x, cov):
    """fn(x) and its covariance ``J cov J^T``, J by central differences (fn is smooth)."""
    value = np.asarray(fn(x), float)
    J = np.empty((value.size, len(x)))
    for j in range(len(x)):
        step = 1e-6 * max(1.0, abs(x[j]))
        dx = np.zeros(len(x))
        dx[j] = step
        J[:, j] = (np.asarray(fn(x + dx)) - np.asarray(fn(x - dx))) / (2 * step)
    return value, J @ cov @ J.T
