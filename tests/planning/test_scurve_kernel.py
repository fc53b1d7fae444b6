"""The planner's compiled kernel against the interpreter's run of the same source, and what the
compiled entries refuse.

``plan_scurve`` and ``plan_scurve_batch`` run ``_plan_terms`` compiled by numba; the interpreter
running the same function (``scurve._plan``) is the reference. Both evaluate the same IEEE
operations in the same order (numba compiles without fast-math), so they agree bit for bit.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from polishbot import _threads
from polishbot.errors import ParameterError
from polishbot.planning import (
    InfeasibleProfileError,
    min_ramp_distance,
    plan_scurve,
    plan_scurve_batch,
    plan_trapezoid,
    scurve,
)


def _cases(n: int, seed: int) -> np.ndarray:
    """Return n feasible sections of every kind: at rest, at speed, just long enough, very long,
    triangular and trapezoidal ramps, reaching vmax or not."""
    rng = np.random.default_rng(seed)
    vmax = 10 ** rng.uniform(-3, 1, n)
    amax = 10 ** rng.uniform(-2, 1.5, n)
    jmax = 10 ** rng.uniform(-1, 3, n)
    v0 = rng.uniform(0, 1, n) * vmax * (rng.random(n) < 0.7)
    vf = rng.uniform(0, 1, n) * vmax * (rng.random(n) < 0.7)
    top = rng.random(n) < 0.1
    vf[top] = vmax[top]
    d_min = np.array(
        [min_ramp_distance(min(a, b), max(a, b), c, d) for a, b, c, d in zip(v0, vf, amax, jmax, strict=True)]
    )
    length = d_min * (1 + 10 ** rng.uniform(-12, 3, n)) + (d_min == 0) * 10 ** rng.uniform(-9, 1, n)
    return np.column_stack([length, v0, vf, vmax, amax, jmax])


def test_compiled_equals_interpreted_bit_for_bit() -> None:
    for row in _cases(4000, 11).tolist():
        compiled = plan_scurve(*row)
        ref = scurve._plan(*row)
        assert compiled == ref
        assert compiled.phase_durations == ref.phase_durations
        assert compiled.phase_lengths == ref.phase_lengths
        assert compiled.peak_velocity == ref.peak_velocity


def test_compiled_terms_equal_interpreted_terms_at_the_edges() -> None:
    # Zero length at rest, lengths of a few ulps, the cruise at vmax, v0 = vf = vmax, huge limits.
    rows = [
        (0.0, 0.0, 0.0, 1.0, 1.0, 1.0),
        (5e-324, 0.0, 0.0, 1.0, 1.0, 20.0),
        (1e-300, 0.3, 0.3, 1.0, 1.0, 20.0),
        (2.0, 1.0, 1.0, 1.0, 1.0, 20.0),
        (0.379, 0.0, 0.05, 0.05, 1.0, 20.0),
        (1e3, 0.0, 0.0, 1e150, 1e-3, 1e-2),
        (1.0, 0.0, 0.0, 1.0, 1e200, 1e300),
    ]
    for row in rows:
        status, values = scurve._plan_kernel(*row)
        out = scurve._plan_terms(*row)
        assert status == out[0] and values == scurve._fields(*row, out[1], out[4:])


def test_profile_is_a_frozen_record() -> None:
    """What a frozen dataclass of its fields would be: built from them in order, equal and hashed
    by them, listed in its repr, immutable, pickled and copied whole."""
    import copy
    import pickle

    p = plan_scurve(0.379, 0.0, 0.05, 0.05, 1.0, 20.0)
    assert isinstance(p, scurve.SCurveProfile)
    fields = (
        p.distance, p.v0, p.vf, p.vmax, p.amax, p.jmax, p.phase_durations, p.phase_lengths,
        p.peak_velocity, p.peak_acceleration, p.peak_deceleration,
    )  # fmt: skip
    same = scurve.SCurveProfile(*fields)
    assert p == same and hash(p) == hash(same)
    assert not p != same  # noqa: SIM202 (the != operator itself)
    assert p != plan_scurve(0.379, 0.0, 0.05, 0.05, 1.0, 21.0) and p != fields
    assert repr(p).startswith("SCurveProfile(distance=0.379, v0=0.0, vf=0.05,")
    assert repr(p).endswith(f"peak_deceleration={p.peak_deceleration!r})")
    for attempt in (
        lambda: setattr(p, "distance", 1.0),
        lambda: delattr(p, "v0"),
        lambda: setattr(p, "x", 1),
    ):
        with pytest.raises(AttributeError):
            attempt()
    p.knots()  # a cached table does not travel or compare
    for other in (pickle.loads(pickle.dumps(p)), copy.copy(p), copy.deepcopy(p)):
        assert other == p and other.phase_lengths == p.phase_lengths
        np.testing.assert_array_equal(other.knots(), p.knots())
    match p:
        case scurve.SCurveProfile(distance, v0, vf):
            assert (distance, v0, vf) == (0.379, 0.0, 0.05)
    pos, vel, _, _ = p.sample(np.array([0.0, p.duration]))
    assert pos[-1] == pytest.approx(0.379, rel=1e-12) and vel[-1] == pytest.approx(0.05, rel=1e-12)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((math.nan, 0.0, 0.0, 1.0, 1.0, 1.0), "distance"),
        ((math.inf, 0.0, 0.0, 1.0, 1.0, 1.0), "distance"),
        ((1.0, math.nan, 0.0, 1.0, 1.0, 1.0), "v0"),
        ((1.0, 0.0, -math.inf, 1.0, 1.0, 1.0), "vf"),
        ((1.0, 0.0, 0.0, math.nan, 1.0, 1.0), "vmax"),
        ((1.0, 0.0, 0.0, 1.0, math.inf, 1.0), "amax"),
        ((1.0, 0.0, 0.0, 1.0, 1.0, -math.inf), "jmax"),
        (("1.0", 0.0, 0.0, 1.0, 1.0, 1.0), None),
        (([1.0], 0.0, 0.0, 1.0, 1.0, 1.0), "distance"),
    ],
)
def test_single_call_refuses_before_the_kernel(args: tuple[object, ...], field: str | None) -> None:
    if field is None:  # a numeric string converts, as float() does
        assert plan_scurve(*args) == plan_scurve(1.0, 0.0, 0.0, 1.0, 1.0, 1.0)  # type: ignore[arg-type]
        return
    with pytest.raises(ParameterError) as info:
        plan_scurve(*args)  # type: ignore[arg-type]
    assert info.value.field == field


def test_single_call_infeasible_names_the_condition() -> None:
    for args, condition in (
        ((1.0, 0.0, 0.0, 0.0, 1.0, 1.0), "vmax_not_positive"),
        ((1.0, 2.0, 0.0, 1.0, 1.0, 1.0), "v0_above_vmax"),
        ((1e-4, 0.0, 0.5, 1.0, 1.0, 10.0), "vf_not_reachable"),
    ):
        with pytest.raises(InfeasibleProfileError) as info:
            plan_scurve(*args)
        assert info.value.condition == condition


def test_threaded_batch_equals_rows_and_names_the_first_bad_row(monkeypatch: pytest.MonkeyPatch) -> None:
    cases = _cases(3 * _threads.PART_ROWS, 12)
    monkeypatch.setattr(_threads, "workers", lambda: 3)
    b = plan_scurve_batch(*cases.T)
    for i in range(0, len(cases), 97):
        p = plan_scurve(*cases[i].tolist())
        assert tuple(b.phase_durations[i]) == p.phase_durations
        assert tuple(b.phase_lengths[i]) == p.phase_lengths
        assert b.peak_velocity[i] == p.peak_velocity
    # Bad rows in the second and third parts: the first of them is named.
    bad = cases.copy()
    bad[2 * _threads.PART_ROWS + 5, 1] = math.nan
    bad[_threads.PART_ROWS + 7, 4] = -1.0
    with pytest.raises(
        InfeasibleProfileError, match=f"amax_not_positive: row {_threads.PART_ROWS + 7}: amax = -1.0"
    ) as info:
        plan_scurve_batch(*bad.T)
    assert info.value.values == {"amax": -1.0}
    bad[_threads.PART_ROWS + 7, 4] = 1.0
    with pytest.raises(ParameterError) as perr:
        plan_scurve_batch(*bad.T)
    assert perr.value.field == f"v0[{2 * _threads.PART_ROWS + 5}]"


@pytest.mark.parametrize(
    "columns",
    [
        (np.ones((2, 2)), 0.0, 0.0, 1.0, 1.0, 1.0),
        (np.ones(3), np.zeros(2), 0.0, 1.0, 1.0, 1.0),
        (np.ones(2), 0.0, 0.0, 1.0, 1.0, np.array([1.0, math.inf])),
        (np.array(["a"]), 0.0, 0.0, 1.0, 1.0, 1.0),
    ],
)
def test_batch_refuses_wrong_shapes_and_values(columns: tuple[object, ...]) -> None:
    with pytest.raises(ParameterError):
        plan_scurve_batch(*columns)


def test_a_forked_process_plans_threaded_batches_with_its_own_threads() -> None:
    # The parent's thread pool made, then a fork (as ProcessPoolExecutor does on Linux): the
    # child's batch must not wait on threads that were not copied.
    import multiprocessing

    cases = _cases(3 * _threads.PART_ROWS, 13)
    expected = plan_scurve_batch(*cases.T).peak_velocity
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as workers:
        got = workers.apply_async(_peaks, (cases,)).get(timeout=60)
    np.testing.assert_array_equal(got, expected)


def _peaks(cases: np.ndarray) -> np.ndarray:
    return plan_scurve_batch(*cases.T).peak_velocity


def test_the_trapezoid_compiled_equals_the_interpreted_one() -> None:
    for row in _cases(500, 14).tolist():
        length, v0, vf, vmax, amax, _ = row
        got = plan_trapezoid(length, v0, vf, vmax, amax)
        assert got == scurve._plan(length, v0, vf, vmax, amax, math.inf)
        assert math.isinf(got.jmax) and got.phase_durations[0] == 0.0


def test_cube_root_is_within_an_ulp_over_the_whole_range() -> None:
    """``_cbrt`` (IEEE arithmetic alone, so that the batch's loops vectorize) within one ulp of
    the true cube root, decided in exact rational arithmetic (no host's libm is the reference:
    numpy's cbrt is up to 2.9 ulp off on some x86 machines): subnormals to the largest float,
    exact cubes, and 0, inf and NaN as they are."""
    rng = np.random.default_rng(21)
    spread = 10 ** rng.uniform(-323.6, 308.25, 20_000)
    ys = np.concatenate([spread, 2.0 ** np.arange(-1074, 1024, 7), [5e-324, 8.0, 27.0, 1e300]])
    for y in ys.tolist():
        r = scurve._cbrt(y)
        # r is within one ulp of ∛y exactly when ∛y lies between r's neighbours: lo³ ≤ y ≤ hi³.
        lo, hi = Fraction(math.nextafter(r, 0.0)), Fraction(math.nextafter(r, math.inf))
        assert lo**3 <= Fraction(y) <= hi**3, (y, r)
    assert scurve._cbrt(27.0) == 3.0 and scurve._cbrt(0.125) == 0.5
    assert scurve._cbrt(0.0) == 0.0 and scurve._cbrt(math.inf) == math.inf
    assert math.isnan(scurve._cbrt(math.nan))


def _interpreted(row: list[float]) -> scurve.SCurveProfile:
    length, v0, vf, vmax, amax, jmax = row
    return scurve._plan(length, min(v0, vmax), min(vf, vmax), vmax, amax, jmax)


@pytest.mark.parametrize("n", [1, 7, scurve.BATCH_BLOCK, 3 * scurve.BATCH_BLOCK + 13])
def test_vectorized_batch_equals_interpreted_rows_bit_for_bit(n: int) -> None:
    """Every row of a batch (its passes vectorized over blocks of rows, the Newton iterations
    masked lane by lane) against the interpreter planning that row alone: batches shorter than
    a block, of exactly one, and ending in a part block; with the edge rows among them."""
    cases = _cases(n, 100 + n)
    edges = np.array(
        [
            (0.0, 0.0, 0.0, 1.0, 1.0, 1.0),
            (5e-324, 0.0, 0.0, 1.0, 1.0, 20.0),
            (1e-300, 0.3, 0.3, 1.0, 1.0, 20.0),
            (2.0, 1.0, 1.0, 1.0, 1.0, 20.0),
            (1e3, 0.0, 0.0, 1e150, 1e-3, 1e-2),
            (1.0, 0.0, 0.0, 1.0, 1e200, 1e300),
            (1.0, 1.0 + 1e-13, 0.0, 1.0, 1.0, 20.0),  # v0 above vmax within the tolerance
        ]
    )
    cases[: min(n, len(edges))] = edges[: min(n, len(edges))]
    b = plan_scurve_batch(*cases.T)
    for i, row in enumerate(cases.tolist()):
        ref = _interpreted(row)
        assert tuple(b.phase_durations[i]) == ref.phase_durations, i
        assert tuple(b.phase_lengths[i]) == ref.phase_lengths, i
        assert (b.peak_velocity[i], b.v0[i], b.vf[i]) == (ref.peak_velocity, ref.v0, ref.vf), i
        assert b.profile(i) == ref, i


def test_batch_takes_any_columns_with_one_compiled_kernel() -> None:
    """Lists, strided and read-only columns, other dtypes and byte orders, broadcast scalars:
    the same results, and numba holds one machine code for them all (the kernel is closed)."""
    cases = _cases(600, 31)
    expected = plan_scurve_batch(*[np.ascontiguousarray(c) for c in cases.T])
    wide = np.repeat(cases, 2, axis=0)[::2]
    readonly = cases.T.copy()
    readonly.flags.writeable = False
    lists, swapped = [c.tolist() for c in cases.T], [c.astype(">f8") for c in cases.T]
    for columns in (cases.T, wide.T, readonly, lists, swapped):
        got = plan_scurve_batch(*columns)
        np.testing.assert_array_equal(got.phase_durations, expected.phase_durations)
        np.testing.assert_array_equal(got.peak_velocity, expected.peak_velocity)
    one = plan_scurve_batch(cases[:, 0], 0.0, 0.0, 1.0, 2.0, 30)
    assert one.vmax.shape == (600,) and np.all(one.jmax == 30.0)
    single = plan_scurve(float(cases[5, 0]), 0.0, 0.0, 1.0, 2.0, 30.0)
    assert tuple(one.phase_durations[5]) == single.phase_durations
    assert len(scurve._plan_batch_kernel.signatures) == 1
    with pytest.raises(TypeError):  # closed: any other type is refused at dispatch, not compiled
        scurve._plan_batch_kernel(*[np.ones(2, np.float32)] * 6, 0, 2, *expected._tables)


def test_batch_out_is_filled_in_place_and_checked() -> None:
    cases = _cases(700, 41)
    fresh = plan_scurve_batch(*cases.T)
    other = plan_scurve_batch(*_cases(700, 42).T)
    got = plan_scurve_batch(*cases.T, out=other)
    assert got is other
    for name in ("phase_durations", "phase_lengths", "peak_velocity", "rise_up", "rise_down", "v0", "jmax"):
        np.testing.assert_array_equal(getattr(got, name), getattr(fresh, name))
    # Inputs that are the batch's own arrays, even in another order, are planned as given.
    names = ("distance", "v0", "vf", "vmax", "amax", "jmax")
    flipped = plan_scurve_batch(*(getattr(fresh, name)[::-1] for name in names))
    same = plan_scurve_batch(*(getattr(got, name)[::-1] for name in names), out=got)
    np.testing.assert_array_equal(same.phase_durations, flipped.phase_durations)
    with pytest.raises(ParameterError, match="must hold the 3 sections planned") as info:
        plan_scurve_batch([1.0, 1.0, 1.0], 0, 0, 1, 1, 1, out=fresh)
    assert info.value.field == "out"
    with pytest.raises(ParameterError, match="must be a batch plan_scurve_batch returned"):
        plan_scurve_batch([1.0], 0, 0, 1, 1, 1, out=np.empty((6, 1)))  # type: ignore[arg-type]
    # A copy (pickled, as to a worker) keeps its arrays, not the tables they viewed: not an out=.
    import copy
    import pickle

    for other_copy in (pickle.loads(pickle.dumps(fresh)), copy.deepcopy(fresh)):
        np.testing.assert_array_equal(other_copy.phase_lengths, fresh.phase_lengths)
        with pytest.raises(ParameterError, match="must be a batch plan_scurve_batch returned"):
            plan_scurve_batch(*cases.T, out=other_copy)
