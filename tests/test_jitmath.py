"""The compiled remainder gives math.remainder's bits (numba compiles neither it nor fmod)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from polishbot._jitmath import remainder

_compiled = njit(remainder)


def test_remainder_equals_pythons_on_random_halfway_and_special_values() -> None:
    rng = np.random.default_rng(3)
    xs = list(rng.normal(0.0, 10.0, 3000)) + list(rng.normal(0.0, 1e6, 500))
    xs += [k * math.pi for k in range(-9, 10)] + [0.0, -0.0, 2.5, -2.5, 3.5, 1e-300, -1e300]
    ys = [2.0 * math.pi, 1.0, 0.75, 1e-3]
    for y in ys:
        for x in xs:
            want = math.remainder(x, y)
            for got in (remainder(x, y), _compiled(x, y)):
                assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), (x, y)
    for x, y in ((math.inf, 1.0), (math.nan, 1.0), (1.0, math.nan)):
        assert math.isnan(_compiled(x, y))
    assert _compiled(2.0, math.inf) == 2.0
    assert math.isnan(_compiled(1.0, 0.0))  # where Python raises
