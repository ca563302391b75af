"""``rmfc.fast_linalg.solve`` is ``np.linalg.solve``, bit for bit."""

import numpy as np
import pytest

from rmfc.fast_linalg import solve


@pytest.mark.parametrize("m, k", [(6, None), (6, 6), (7, 6), (3, 1)])
def test_solve_is_numpys_bit_for_bit(m, k):
    rng = np.random.default_rng(m * 10 + (k or 0))
    for _ in range(200):
        a = rng.standard_normal((m, m)) * 10.0 ** rng.integers(-6, 6)
        b = rng.standard_normal(m if k is None else (m, k))
        expected = np.linalg.solve(a, b)
        got = solve(a, b)
        assert got.shape == expected.shape and got.dtype == expected.dtype
        assert got.tobytes() == expected.tobytes()


def test_solve_takes_views_as_numpy_does():
    """A transposed view (the applied-wrench model's J^T) gives numpy's bits too."""
    rng = np.random.default_rng(1)
    a, J = rng.standard_normal((7, 7)), rng.standard_normal((6, 7))
    assert solve(a, J.T).tobytes() == np.linalg.solve(a, J.T).tobytes()


def test_a_singular_matrix_raises_as_numpy_does():
    a = np.array([[1.0, 2.0], [2.0, 4.0]])
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        solve(a, np.ones(2))
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        solve(a, np.ones((2, 2)))
    # the error state is restored: a division by zero warns again afterwards
    with pytest.warns(RuntimeWarning):
        np.ones(1) / np.zeros(1)


def test_numpy_2_gets_the_unwrapped_solve():
    """The private names it reaches for are numpy 2's: there the fallback is not taken
    (the install's numpy, which pip gives as 2.x for both drakes)."""
    import rmfc.fast_linalg as fast_linalg

    assert int(np.__version__.split(".")[0]) < 2 or fast_linalg.solve is fast_linalg._solve
