"""polishbot._borrowing: kernels compiled without numba's reference counting."""

from __future__ import annotations

import numpy as np
import pytest
from numba.core.errors import TypingError

from polishbot._borrowing import borrowing


def test_a_borrowing_kernel_works_on_the_callers_arrays() -> None:
    @borrowing(cache=False)
    def scale(a: np.ndarray, out: np.ndarray, k: float) -> float:
        row = a[1]  # a view: no count taken, none needed within the call
        for i in range(row.shape[0]):
            out[i] = k * row[i]
        return float(out.sum())

    a = np.arange(6.0).reshape(2, 3)
    out = np.zeros(3)
    assert scale(a, out, 2.0) == 24.0
    np.testing.assert_array_equal(out, [6.0, 8.0, 10.0])


@pytest.mark.parametrize("body", ["allocates", "returns a new array"])
def test_a_borrowing_kernel_that_would_own_an_array_is_refused_when_compiled(body: str) -> None:
    if body == "allocates":

        def f(a: np.ndarray) -> float:
            b = np.zeros(a.shape[0])
            return float(b[0])
    else:

        def f(a: np.ndarray) -> float:
            return a.copy()

    kernel = borrowing(cache=False)(f)
    with pytest.raises(TypingError):
        kernel(np.ones(3))
