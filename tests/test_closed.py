"""A kernel closed to one signature (polishbot._closed), from several threads and again."""

from __future__ import annotations

import threading

import numba
import numpy as np
import pytest

from polishbot._closed import closed


def test_a_kernel_is_closed_once_from_many_threads() -> None:
    """The first uses of a closed kernel from several threads at once (numba refuses to compile
    a closed kernel again, even for the signature it has): each gets the kernel, which then
    refuses other types without compiling them."""

    @numba.njit
    def twice(x: float) -> float:
        return 2.0 * x

    got: list[object] = []
    errors: list[BaseException] = []

    def first_use() -> None:
        try:
            got.append(closed(twice, "float64(float64)")(1.5))
        except BaseException as exc:  # any failure of a thread is the test's
            errors.append(exc)

    threads = [threading.Thread(target=first_use) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and got == [3.0] * 4
    assert closed(twice, "float64(float64)") is twice and len(twice.signatures) == 1
    with pytest.raises(TypeError):
        twice(np.arange(3))
