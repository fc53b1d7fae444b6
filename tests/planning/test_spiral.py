"""The spiral's plan: the deputy body's rate, acceleration and jerk within their limits, the
helix's pitch per turn, constant surface speed where the cap does not bind, the end at rest at
the far pole, the rate's ramps against Ruckig's velocity interface, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.errors import ParameterError
from polishbot.planning import shell_inner_wall_path
from polishbot.planning.spiral import SpiralLimits, Table, plan_spiral

ruckig = pytest.importorskip("ruckig")

DT = 1e-3
LIMITS = SpiralLimits(1.0, 2.0, 20.0)
PATH = shell_inner_wall_path(0.12, 0.05, None, 0.5)
_S = np.linspace(0.0, PATH.length, 2001)
_RHO = np.abs(PATH.point(_S)[:, 1])


def rho(s: float) -> float:
    return float(np.interp(s, _S, _RHO))


@pytest.fixture(scope="module")
def plan():  # type: ignore[no-untyped-def]
    return plan_spiral(PATH.length, rho, lambda s: 0.012, 0.08, LIMITS, DT)


def test_the_deputy_body_stays_within_its_rate_acceleration_and_jerk(plan) -> None:  # type: ignore[no-untyped-def]
    """|φ̇| ≤ ω_max, |φ̈| ≤ α_max and the sampled jerk within j_max, to 1e-9 relative."""
    assert plan.rate.max() <= LIMITS.rate * (1 + 1e-9) and plan.rate.min() >= 0.0
    assert np.abs(plan.accel).max() <= LIMITS.accel * (1 + 1e-9)
    assert np.abs(np.diff(plan.accel) / DT).max() <= LIMITS.jerk * (1 + 1e-9)


def test_the_helix_advances_by_its_pitch_per_turn_and_ends_at_rest(plan) -> None:  # type: ignore[no-untyped-def]
    """s(φ + 2π) − s(φ) = p (the feed geared to the rotation, ramps included), the spiral
    covers the meridian within 1 mm of the far pole, and the shell comes to rest."""
    turns = np.arange(0.0, plan.phi[-1] - 2.0 * math.pi, 0.37)
    advance = np.interp(turns + 2.0 * math.pi, plan.phi, plan.s) - np.interp(turns, plan.phi, plan.s)
    np.testing.assert_allclose(advance, 0.012, rtol=1e-6)
    assert plan.s[0] == 0.0 and PATH.length - plan.s[-1] < 1e-3
    assert plan.rate[-1] < 1e-9 and abs(plan.accel[-1]) < 1e-6


def test_the_surface_speed_is_constant_where_the_cap_does_not_bind(plan) -> None:  # type: ignore[no-untyped-def]
    """ρ·φ̇ = v_c within 0.1 % on the cylinder (ρ = 0.12 m: φ̇ = 0.67 rad/s, below ω_max), and
    φ̇ = ω_max where v_c/ρ is beyond it (near the poles) once the ramp is done."""
    r = np.array([rho(x) for x in plan.s])
    cyl = np.abs(r - 0.12) < 1e-9
    steady = cyl & (np.abs(plan.accel) < 1e-9)
    assert steady.sum() > 1000
    np.testing.assert_allclose(plan.surface_speed[steady], 0.08, rtol=1e-3)
    capped = (
        (0.08 / np.maximum(r, 1e-9) > 1.05) & (np.abs(plan.accel) < 1e-9) & (plan.t > 1.0) & (plan.rate > 0.5)
    )
    assert capped.any()
    np.testing.assert_allclose(plan.rate[capped], LIMITS.rate, rtol=1e-6)


@pytest.mark.parametrize(("w_max", "a_max", "j_max"), [(1.0, 2.0, 20.0), (0.3, 2.0, 5.0), (2.0, 0.5, 50.0)])
def test_the_spin_up_takes_ruckigs_time_optimal_ramp(w_max: float, a_max: float, j_max: float) -> None:
    """From rest to ω_max (the pole: capped from the start): the rate first reaches ω_max within
    2 samples of Ruckig's velocity-interface duration for the same limits."""
    p = plan_spiral(0.2, lambda s: 1e-3, lambda s: 0.01, 1.0, SpiralLimits(w_max, a_max, j_max), DT)
    reached = float(p.t[np.argmax(p.rate >= w_max * (1 - 1e-6))])
    inp = ruckig.InputParameter(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_velocity, inp.target_acceleration = [w_max], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [w_max], [a_max], [j_max]
    traj = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, traj)
    assert abs(reached - traj.duration) <= 2 * DT + 1e-9


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"surface_speed": float("nan")}, "surface_speed"),
        ({"surface_speed": -1.0}, "surface_speed"),
        ({"limits": SpiralLimits(1.0, float("inf"), 20.0)}, "accel"),
        ({"pitch": lambda s: 0.0}, "pitch"),
        ({"pitch": lambda s: float("nan")}, "pitch"),
        ({"pitch": lambda s: 1e-6}, "pitch"),  # too many samples: refused before the work
        ({"limits": SpiralLimits(1.0, 2.0, 20.0, feed=1e-4)}, "feed"),
    ],
)
def test_bad_requests_are_refused_naming_the_value(kwargs: dict, name: str) -> None:  # type: ignore[type-arg]
    args = {
        "length": PATH.length,
        "rho": rho,
        "pitch": lambda s: 0.012,
        "surface_speed": 0.08,
        "limits": LIMITS,
    }
    args.update(kwargs)
    with pytest.raises(ParameterError) as err:
        plan_spiral(**args)
    assert err.value.field == name


@pytest.mark.parametrize(
    "pitch",
    [Table.constant(0.012), Table(np.linspace(0.0, PATH.length, 37), 0.008 + 0.006 * np.linspace(0, 1, 37))],
    ids=["constant", "tabulated"],
)
def test_the_compiled_plan_equals_the_interpreters_bit_for_bit(pitch: Table) -> None:
    """Given ρ and the pitch as tables, the plan runs in machine code (np.interp there); given the
    same as plain functions, in the interpreter: every sample alike."""
    table = Table(_S, _RHO)
    fast = plan_spiral(PATH.length, table, pitch, 0.08, LIMITS, DT, start=0.01)
    ref = plan_spiral(PATH.length, lambda s: table(s), lambda s: pitch(s), 0.08, LIMITS, DT, start=0.01)
    assert len(fast.t) == len(ref.t) > 1000
    names = ("t", "phi", "rate", "accel", "s", "feed", "feed_accel", "feed_jerk", "pitch", "surface_speed")
    for name in names:
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)


def test_a_compiled_plan_longer_than_its_estimate_is_planned_whole(monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernel's buffer is sized from the bound's estimate; a plan that outgrows it is planned
    again into the most allowed, the same samples."""
    from polishbot.planning import spiral

    table = Table(_S, _RHO)
    whole = plan_spiral(PATH.length, table, Table.constant(0.012), 0.08, LIMITS, DT)
    real = spiral._steps_kernel
    sizes: list[int] = []

    def short_first(*args):  # type: ignore[no-untyped-def]
        out = args[-1]
        sizes.append(out.shape[1])
        return real(*args[:-1], out[:, :100] if len(sizes) == 1 else out)

    monkeypatch.setattr(spiral, "_steps_kernel", short_first)
    again = plan_spiral(PATH.length, table, Table.constant(0.012), 0.08, LIMITS, DT)
    assert len(sizes) == 2 and sizes[1] == spiral.MAX_SAMPLES + 1
    np.testing.assert_array_equal(again.s, whole.s)


@pytest.mark.parametrize(
    ("s", "y"),
    [(np.array([0.0, 1.0]), np.array([1.0])), (np.array([0.0, 0.0]), np.ones(2)),
     (np.array([0.0, np.nan]), np.ones(2)), (np.array([0.0, 1.0]), np.array([1.0, np.inf]))],
)  # fmt: skip
def test_a_table_refuses_nodes_it_cannot_interpolate(s: np.ndarray, y: np.ndarray) -> None:
    with pytest.raises(ParameterError):
        Table(s, y)


def test_a_tabulated_pitch_with_a_node_at_or_below_zero_is_refused_before_the_work() -> None:
    """A dip between the bound's 64 probes is still found: every node of a table is checked."""
    nodes = np.linspace(0.0, PATH.length, 1001)
    pitch = np.full(len(nodes), 0.012)
    pitch[500] = 0.0
    with pytest.raises(ParameterError) as err:
        plan_spiral(PATH.length, Table(_S, _RHO), Table(nodes, pitch), 0.08, LIMITS, DT)
    assert err.value.field == "pitch"
