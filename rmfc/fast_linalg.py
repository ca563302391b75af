"""``np.linalg.solve`` without its Python wrapper, for the controller's per-tick solves.

The wrapper's type checks and ``np.errstate`` cost a few microseconds a call, more than
the LAPACK solve of a 6 x 6 system. ``solve`` calls the same gufunc the wrapper ends in,
with the same signature and the same floating-point error state (a singular matrix
raises ``LinAlgError``), so its results are the wrapper's bit for bit
(tests/math/test_fast_linalg.py). Those are numpy 2's private names: with a numpy
without them, ``solve`` is ``np.linalg.solve`` itself.
"""

from __future__ import annotations

import numpy as np
from numpy.linalg import LinAlgError

try:
    from numpy._core._ufunc_config import _extobj_contextvar
    from numpy._core.umath import _make_extobj
    from numpy.linalg import _umath_linalg
except ImportError:  # another numpy's layout: its public solve
    _umath_linalg = None


def _raise_singular(err, flag):
    raise LinAlgError("Singular matrix")


def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for float64 arrays: a (m x m), b (m,) or (m x k)."""
    gufunc = _umath_linalg.solve1 if b.ndim == 1 else _umath_linalg.solve
    token = _extobj_contextvar.set(_SOLVE_ERRORS)
    try:
        return gufunc(a, b, signature="dd->d")
    finally:
        _extobj_contextvar.reset(token)


if _umath_linalg is None:
    solve = np.linalg.solve
else:
    # np.linalg.solve's ``np.errstate(...)``, made once: entering it means setting this.
    _SOLVE_ERRORS = _make_extobj(call=_raise_singular, invalid="call", over="ignore", divide="ignore",
                                 under="ignore")
    solve = _solve
