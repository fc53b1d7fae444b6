"""polishbot._firstclass: a kernel handed to another through its address."""

from __future__ import annotations

import numpy as np
from numba import njit, typeof, types

from polishbot._firstclass import FirstClass

SIGNATURE = types.float64(types.float64[::1], types.float64)


@njit(cache=False)
def _add(a: np.ndarray, x: float) -> float:
    a[0] += x
    return float(a[0])


@njit(cache=False)
def _twice(fn: object, a: np.ndarray) -> float:
    fn(a, 1.0)
    return fn(a, 2.0)


def test_a_kernel_calls_another_through_its_address() -> None:
    f = FirstClass(_add, SIGNATURE)
    a = np.zeros(1)
    assert _twice(f, a) == 3.0 and a[0] == 3.0
    # Its numba type and address are found once, not per call.
    assert typeof(f) is typeof(f) is f.numba_type
    assert f.__wrapper_address__() == f.__wrapper_address__() > 0
    # The caller was compiled against the signature, not the callee.
    (sig,) = _twice.signatures
    assert sig[0] == types.FunctionType(SIGNATURE)


def test_the_loops_estimator_functions_have_the_signatures_the_loop_holds() -> None:
    from polishbot.sensing import _estimator_kernel as ek

    for in_kernel in (True, False):
        update, query = ek.loop_functions(in_kernel)
        assert update.signature() == ek.UPDATE_SIGNATURE and query.signature() == ek.QUERY_SIGNATURE
        assert ek.loop_functions(in_kernel)[0] is update  # made once
    assert ek.loop_functions(True)[1].kernel is ek.est_query
    assert ek.loop_functions(False)[1].kernel is ek._no_query
