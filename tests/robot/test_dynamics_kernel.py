"""The compiled dynamics against the interpreter's run of the same generated source, and what the
compiled entries refuse.

``inverse_dynamics`` and ``forward_dynamics`` run numba's compilation of the generated
``inverse_dynamics_s`` and ``forward_terms_s`` (and the 3×3 solve), for one state and for
batches; the interpreter running those functions on Python floats is the reference. Numba
compiles without fast-math and calls the same libm, so they agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot import _threads
from polishbot.errors import ParameterError
from polishbot.robot import RobotParams, forward_dynamics, inverse_dynamics
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot import _dynamics_kernel as _kernel
from polishbot.robot._sym3 import solve_sym3


def _states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-1, 2, n), rng.uniform(-4, 4, (n, 2))])
    return q, rng.normal(0, 3, (n, 3)), rng.normal(0, 30, (n, 3))


def _ref_inverse(p: RobotParams, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    return np.array(gen.inverse_dynamics_s(*p.dynamics_constants, *q.tolist(), *qd.tolist(), *qdd.tolist()))


def _ref_forward(p: RobotParams, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
    m = gen.forward_terms_s(*p.dynamics_constants, *q.tolist(), *qd.tolist())
    t = tau.tolist()
    return np.array(solve_sym3(*m[:6], t[0] - m[6], t[1] - m[7], t[2] - m[8]))


@pytest.mark.parametrize("params", [RobotParams(), RobotParams().replace(m3=7.5, l2=0.4, c2=3.0, g=0.0)])
def test_single_and_batch_equal_the_interpreted_source_bit_for_bit(params: RobotParams) -> None:
    q, qd, acc = _states(500, 3)
    tau_b = inverse_dynamics(params, q, qd, acc)
    qdd_b = forward_dynamics(params, q, qd, acc)
    for i in range(len(q)):
        ref_t = _ref_inverse(params, q[i], qd[i], acc[i])
        ref_a = _ref_forward(params, q[i], qd[i], acc[i])
        np.testing.assert_array_equal(inverse_dynamics(params, q[i], qd[i], acc[i]), ref_t)
        np.testing.assert_array_equal(forward_dynamics(params, q[i], qd[i], acc[i]), ref_a)
        np.testing.assert_array_equal(tau_b[i], ref_t)
        np.testing.assert_array_equal(qdd_b[i], ref_a)


def test_threaded_batch_equals_one_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    p = RobotParams()
    q, qd, acc = _states(3 * _threads.PART_ROWS + 5, 4)
    one_t, one_a = inverse_dynamics(p, q, qd, acc), forward_dynamics(p, q, qd, acc)
    monkeypatch.setattr(_threads, "workers", lambda: 3)
    np.testing.assert_array_equal(inverse_dynamics(p, q, qd, acc), one_t)
    np.testing.assert_array_equal(forward_dynamics(p, q, qd, acc), one_a)


def test_layouts_other_than_contiguous_give_the_same_answer() -> None:
    p = RobotParams()
    q, qd, acc = _states(4, 5)
    wide = np.zeros((3, 6))
    wide[:, ::2] = q[:3]
    strided = wide[0, ::2]  # shape (3,), stride 16 bytes
    assert not strided.flags.c_contiguous
    one = inverse_dynamics(p, q[0], qd[0], acc[0])
    np.testing.assert_array_equal(inverse_dynamics(p, strided, qd[0], acc[0]), one)
    back = forward_dynamics(p, q[:3][::-1], qd[:3][::-1], acc[:3][::-1])
    np.testing.assert_array_equal(back, forward_dynamics(p, q[:3], qd[:3], acc[:3])[::-1])
    # Lists, integers and read-only arrays take the checked path, same answer.
    ro = q[0].copy()
    ro.flags.writeable = False
    np.testing.assert_array_equal(inverse_dynamics(p, ro, qd[0], acc[0]), one)
    np.testing.assert_array_equal(inverse_dynamics(p, q[0].tolist(), qd[0].tolist(), acc[0].tolist()), one)
    whole = np.array([1, 0, 2])
    np.testing.assert_array_equal(
        inverse_dynamics(p, whole, qd[0], acc[0]), _ref_inverse(p, 1.0 * whole, qd[0], acc[0])
    )
    np.testing.assert_array_equal(
        forward_dynamics(p, whole, qd[0], acc[0]), _ref_forward(p, 1.0 * whole, qd[0], acc[0])
    )
    # None of them made numba compile the single-state kernels for their types: one signature each.
    assert _kernel.inverse_one.signatures == _kernel.forward_one.signatures
    assert len(_kernel.inverse_one.signatures) == 1


BAD = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("which", [0, 1, 2])
@pytest.mark.parametrize("entry", ["inverse", "forward"])
def test_non_finite_input_is_refused_naming_it(bad: float, which: int, entry: str) -> None:
    p = RobotParams()
    args = [np.array([0.5, 0.1, -0.2]), np.array([0.1, 0.2, 0.3]), np.array([0.3, 0.2, 0.1])]
    names = ("q", "qd", "qdd" if entry == "inverse" else "tau")
    f = inverse_dynamics if entry == "inverse" else forward_dynamics
    for col in range(3):
        single = [a.copy() for a in args]
        single[which][col] = bad
        with pytest.raises(ParameterError) as info:
            f(p, *single)
        assert info.value.field == names[which]
    batch = [np.tile(a, (5000, 1)) for a in args]
    batch[which][4321, 1] = bad
    with pytest.raises(ParameterError, match="row 4321") as info:
        f(p, *batch)
    assert info.value.field == names[which]


@pytest.mark.parametrize(
    "shapes",
    [((3,), (3,), (2,)), ((4,),) * 3, ((2, 3), (3, 3), (3, 3)), ((2, 3), (3,), (2, 3)), ((3, 3, 1),) * 3],
)
@pytest.mark.parametrize("entry", [inverse_dynamics, forward_dynamics])
def test_wrong_shapes_are_refused(shapes: tuple[tuple[int, ...], ...], entry: object) -> None:
    args = [np.zeros(s) for s in shapes]
    with pytest.raises(ParameterError):
        entry(RobotParams(), *args)  # type: ignore[operator]


def test_overflow_to_inf_is_returned_as_the_checked_path_does() -> None:
    # Finite inputs whose τ overflows: the kernel declines and the checked path computes the same.
    p = RobotParams()
    q, qd, qdd = np.array([0.5, 0.1, -0.2]), np.array([1e200, 0.0, 0.0]), np.array([1e308, 1e308, 1e308])
    out = inverse_dynamics(p, q, qd, qdd)
    np.testing.assert_array_equal(out, _ref_inverse(p, q, qd, qdd))
