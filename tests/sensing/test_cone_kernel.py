"""The rangefinder's cone (polishbot.sensing.array.cone_range) against brute force: the wall
sampled densely, every sample inside the beam and its range, the nearest taken. Seeded beams at
walls of several shapes (the shell seen past its poles, a bumpy wall, a straight one, beams that
miss). And the ray (Surface.intersect_ray) against the closed-form hit on a circle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Deviations, Surface
from polishbot.geometry import Line, Path
from polishbot.planning import shell_inner_wall_path
from polishbot.sensing.array import _nearest_in_cone, cone_range

SHELL = Surface.from_path(shell_inner_wall_path(0.313, 0.85, None, 0.5)).past_poles()
BUMPY = Deviations(bumps=20, bump_height=0.004, bump_width=0.003, waviness_amplitude=0.002, seed=4).apply(
    Surface.from_path(shell_inner_wall_path(0.2, 0.3, None, 0.5))
)
STRAIGHT = Surface.from_path(Path((Line((0.3, 0.313), (1.6, 0.313)),)))
#: Samples per segment of the brute force.
PER_SEGMENT = 64


def brute_force(wall: Surface, face: np.ndarray, axis: np.ndarray, half: float) -> tuple[float, float]:
    """Return (the least distance, the spacing of the samples) over the wall's dense samples
    inside the cone (inf: none)."""
    v = wall.vertices
    u = np.linspace(0.0, 1.0, PER_SEGMENT + 1)[:-1]
    pts = (v[:-1, None, :] + u[None, :, None] * (v[1:] - v[:-1])[:, None, :]).reshape(-1, 2)
    pts = np.vstack([pts, v[-1:]])
    w = pts - face
    d = np.hypot(w[:, 0], w[:, 1])
    inside = (w @ axis) >= math.cos(half) * d
    spacing = float(np.max(np.hypot(*(v[1:] - v[:-1]).T))) / PER_SEGMENT
    return (float(d[inside].min()) if inside.any() else math.inf), spacing


def _distance_to_wall(wall: Surface, p: np.ndarray) -> float:
    a, b = wall.vertices[:-1], wall.vertices[1:]
    e = b - a
    t = np.clip(((p - a) * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * e - p).T)))


@pytest.mark.parametrize(("name", "wall"), [("shell", SHELL), ("bumpy", BUMPY), ("straight", STRAIGHT)])
def test_the_cone_range_is_the_nearest_wall_point_in_the_beam_as_brute_force_finds_it(
    name: str, wall: Surface
) -> None:
    rng = np.random.default_rng(11)
    lo, hi = wall.vertices.min(axis=0), wall.vertices.max(axis=0)
    hits = misses = 0
    for _ in range(300):
        face = np.array([rng.uniform(lo[0], hi[0]), rng.uniform(-0.05, 0.05)])
        angle = rng.uniform(-math.pi, math.pi)
        axis = np.array([math.cos(angle), math.sin(angle)])
        half, reach = rng.uniform(0.02, 0.5), rng.uniform(0.05, 0.8)
        got = cone_range(wall, face, axis, half, reach)
        best, h = brute_force(wall, face, axis, half)
        case = (name, face.tolist(), axis.tolist(), half, reach)
        if got is None:
            assert best > reach - h, case  # nothing the brute force sees within the range
            misses += 1
            continue
        dist, point = got
        # The point is on the wall, inside the beam, at its distance; none of the samples nearer.
        assert _distance_to_wall(wall, point) < 1e-9, case
        w = point - face
        assert math.hypot(*w) == pytest.approx(dist, rel=1e-12)
        assert w @ axis >= math.cos(half) * dist - 1e-9, case
        assert dist <= best + 1e-9, case
        if best <= reach:
            # Distance is 1-Lipschitz along the wall: the samples come within a spacing of it.
            assert dist >= best - h - 1e-9, case
            hits += 1
    assert hits > 50 and misses > 20  # both outcomes exercised


@pytest.mark.parametrize(("name", "wall"), [("shell", SHELL), ("bumpy", BUMPY)])
def test_the_interpreter_runs_the_same_cone_as_the_compiled_kernel(name: str, wall: Surface) -> None:
    rng = np.random.default_rng(5)
    for _ in range(40):
        face = np.array([rng.uniform(0.3, 1.5), rng.uniform(-0.05, 0.05)])
        axis = np.array([rng.uniform(-0.3, 0.3), 1.0])
        half, reach = rng.uniform(0.02, 0.3), rng.uniform(0.2, 0.8)
        a = cone_range(wall, face, axis, half, reach)
        b = cone_range(wall, face, axis, half, reach, compiled=False)
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            assert a[0] == pytest.approx(b[0], rel=1e-12, abs=1e-15)
            np.testing.assert_allclose(a[1], b[1], rtol=1e-12, atol=1e-15)


def test_a_narrow_beam_between_coarse_vertices_and_between_all_vertices() -> None:
    """A straight wall with vertices 1 mm apart, 0.313 m from the face. At α = 3 mrad no sixth
    vertex lies in the cone but two do: the dense search finds the foot of the perpendicular,
    0.313 m. At α = 1 mrad none does: the edge rays hit at 0.313/cos α."""
    face, axis = np.array([0.9025, 0.0]), np.array([0.0, 1.0])
    for half, expected in ((0.003, 0.313), (0.001, 0.313 / math.cos(0.001))):
        got = cone_range(STRAIGHT, face, axis, half, 0.8)
        assert got is not None
        assert got[0] == pytest.approx(expected, abs=1e-9)


def test_a_beam_with_no_vertex_inside_is_ranged_by_its_edge_rays() -> None:
    """A wall sampled every 50 mm: a narrow beam between two vertices holds none, so the range
    is the nearer hit of its edge rays, which on a straight wall at height 0.3 m is
    0.3 / cos(tilt ∓ α) for the beam's tilt."""
    wall = Surface.from_function(lambda s: np.column_stack([s - 1.0, 0.3 + 0.0 * s]), 2.0, spacing=0.05)
    seen = 0
    for x in np.linspace(-0.5, 0.5, 21):
        for half in (0.005, 0.01, 0.02):
            tilt = math.atan2(0.1 * x, 1.0)
            face, axis = np.array([x, 0.0]), np.array([math.sin(tilt), math.cos(tilt)])
            got = cone_range(wall, face, axis, half, 1.0)
            assert got is not None
            empty = _nearest_in_cone(wall.vertices, 1, x, 0.0, axis[0], axis[1], math.cos(half), 1.06) < 0
            if empty:
                seen += 1
                assert got[0] == pytest.approx(0.3 / math.cos(abs(tilt) - half), rel=1e-12)
            else:
                assert got[0] == pytest.approx(0.3 / math.cos(max(abs(tilt) - half, 0.0)), abs=1e-12)
    assert seen > 0  # beams with no vertex inside were hit (by their edge rays)


@pytest.mark.parametrize(
    ("face", "axis", "alpha", "reach", "field"),
    [
        ((math.nan, 0.0), (0.0, 1.0), 0.1, 1.0, "face"),
        ((0.0, math.inf), (0.0, 1.0), 0.1, 1.0, "face"),
        ((0.0, 0.0, 0.0), (0.0, 1.0), 0.1, 1.0, "face"),
        (("a", "b"), (0.0, 1.0), 0.1, 1.0, "face"),
        ((0.0, 0.0), (0.0, math.nan), 0.1, 1.0, "axis"),
        ((0.0, 0.0), (0.0, 0.0), 0.1, 1.0, "axis"),
        ((0.0, 0.0), [[0.0, 1.0]], 0.1, 1.0, "axis"),
        ((0.0, 0.0), (0.0, 1.0), math.nan, 1.0, "half_angle"),
        ((0.0, 0.0), (0.0, 1.0), 0.0, 1.0, "half_angle"),
        ((0.0, 0.0), (0.0, 1.0), 2.0, 1.0, "half_angle"),
        ((0.0, 0.0), (0.0, 1.0), 0.1, math.inf, "max_range"),
        ((0.0, 0.0), (0.0, 1.0), 0.1, -1.0, "max_range"),
    ],
)
def test_bad_beams_are_refused_before_the_kernel(
    face: object, axis: object, alpha: float, reach: float, field: str
) -> None:
    from polishbot.errors import ParameterError

    with pytest.raises(ParameterError) as info:
        cone_range(STRAIGHT, face, axis, alpha, reach)  # type: ignore[arg-type]
    assert info.value.field == field


def test_a_ray_hits_a_circle_where_the_closed_form_says() -> None:
    """A circle of radius R sampled into some 4000 chords, rays from inside: the hit lies within
    the chords' sag of the circle's closed-form hit (along the ray, the sag over the cosine of the
    incidence), and short of it there is none."""
    R, n = 0.3, 4000
    circle = Surface.from_function(
        lambda s: np.column_stack([R * np.cos(s / R), R * np.sin(s / R)]),
        2 * math.pi * R,
        spacing=2 * math.pi * R / n,
    )
    chord = float(np.max(np.hypot(*np.diff(circle.vertices, axis=0).T)))
    sag = R - math.sqrt(R * R - 0.25 * chord * chord) + 1e-15
    rng = np.random.default_rng(3)
    for _ in range(200):
        o = rng.uniform(-0.1, 0.1, size=2)
        a = rng.uniform(-math.pi, math.pi)
        d = np.array([math.cos(a), math.sin(a)])
        # |o + t d| = R: t = −o·d + √((o·d)² − |o|² + R²)
        od = float(o @ d)
        t = -od + math.sqrt(od * od - float(o @ o) + R * R)
        for compiled in (True, False):
            hit = circle.intersect_ray(o, 3.0 * d, compiled=compiled)
            assert hit is not None
            incidence = abs(float(d @ (o + t * d))) / R
            assert abs(hit.distance - t) <= sag / incidence + 1e-12
            assert R - sag - 1e-12 <= np.hypot(*hit.point) <= R + 1e-12
        assert circle.intersect_ray(o, d, max_distance=t - 2 * sag / incidence - 1e-9) is None
