"""The compiled cone range against its numpy reference: seeded beams at walls of several
shapes (the shell seen past its poles, a bumpy wall, a thin sliver between vertices, beams that
miss), the same hit or miss and the same distance and point, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.environment import Deviations, Surface
from polishbot.geometry import Line, Path
from polishbot.planning import shell_inner_wall_path
from polishbot.sensing.array import cone_range, cone_range_reference

SHELL = Surface.from_path(shell_inner_wall_path(0.313, 0.85, None, 0.5)).past_poles()
BUMPY = Deviations(bumps=20, bump_height=0.004, bump_width=0.003, waviness_amplitude=0.002, seed=4).apply(
    Surface.from_path(shell_inner_wall_path(0.2, 0.3, None, 0.5))
)
STRAIGHT = Surface.from_path(Path((Line((0.3, 0.313), (1.6, 0.313)),)))


@pytest.mark.parametrize(("name", "wall"), [("shell", SHELL), ("bumpy", BUMPY), ("straight", STRAIGHT)])
def test_the_compiled_cone_range_is_the_reference_bit_for_bit(name: str, wall: Surface) -> None:
    rng = np.random.default_rng(11)
    lo, hi = wall.vertices.min(axis=0), wall.vertices.max(axis=0)
    hits = misses = 0
    for _ in range(600):
        face = np.array([rng.uniform(lo[0], hi[0]), rng.uniform(-0.05, 0.05)])
        angle = rng.uniform(-math.pi, math.pi)
        axis = np.array([math.cos(angle), math.sin(angle)])
        half, reach = rng.uniform(0.02, 0.5), rng.uniform(0.05, 0.8)
        got, want = (
            cone_range(wall, face, axis, half, reach),
            cone_range_reference(wall, face, axis, half, reach),
        )
        assert (got is None) == (want is None), (name, face, axis, half, reach)
        if got is not None and want is not None:
            assert got[0] == want[0] and np.array_equal(got[1], want[1])
            hits += 1
        else:
            misses += 1
    assert hits > 100 and misses > 20  # both outcomes exercised


def test_a_narrow_beam_between_coarse_vertices_and_between_all_vertices() -> None:
    """A straight wall with vertices 1 mm apart, 0.313 m from the face. At α = 3 mrad no sixth
    vertex lies in the cone but two do: the dense search finds the foot of the perpendicular,
    0.313 m. At α = 1 mrad none does: the edge rays hit at 0.313/cos α. Both ways agree."""
    face, axis = np.array([0.9025, 0.0]), np.array([0.0, 1.0])
    for half, expected in ((0.003, 0.313), (0.001, 0.313 / math.cos(0.001))):
        got = cone_range(STRAIGHT, face, axis, half, 0.8)
        want = cone_range_reference(STRAIGHT, face, axis, half, 0.8)
        assert got is not None and want is not None
        assert got[0] == want[0] == pytest.approx(expected, abs=1e-9)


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


def test_the_ray_kernel_equals_intersect_ray_bit_for_bit() -> None:
    from polishbot.sensing._cone_kernel import ray_kernel

    rng = np.random.default_rng(21)
    hits = 0
    for _ in range(400):
        o = np.array([rng.uniform(0.2, 1.7), rng.uniform(-0.1, 0.3)])
        d = rng.normal(size=2)
        reach = float(rng.choice([0.05, 0.3, 2.0, math.inf]))
        ref = SHELL.intersect_ray(o, d, reach)
        dn = d / math.sqrt(d[0] * d[0] + d[1] * d[1])  # as intersect_ray normalizes it
        k, t = ray_kernel(SHELL.vertices, float(o[0]), float(o[1]), float(dn[0]), float(dn[1]), reach)
        assert (k >= 0) == (ref is not None)
        if ref is not None:
            hits += 1
            assert t == ref.distance
            np.testing.assert_array_equal(o + t * dn, ref.point)
    assert 50 < hits < 400  # both outcomes were exercised


def test_a_beam_with_no_vertex_inside_takes_its_edge_rays_alike() -> None:
    # A wall sampled every 50 mm: a narrow beam between two vertices holds none, so the kernel
    # takes its edge rays (edge_rays) and the reference intersect_ray's.
    from polishbot.sensing._cone_kernel import _nearest_in_cone

    wall = Surface.from_function(lambda s: np.column_stack([s - 1.0, 0.3 + 0.0 * s]), 2.0, spacing=0.05)
    seen = 0
    for x in np.linspace(-0.5, 0.5, 21):
        for angle in (0.005, 0.01, 0.02):
            face, axis = np.array([x, 0.0]), np.array([0.1 * x, 1.0]) / math.hypot(0.1 * x, 1.0)
            got = cone_range(wall, face, axis, angle, 1.0)
            ref = cone_range_reference(wall, face, axis, angle, 1.0)
            assert (got is None) == (ref is None)
            if got is not None and ref is not None:
                assert got[0] == ref[0]
                np.testing.assert_array_equal(got[1], ref[1])
                cos_a = math.cos(angle)
                empty = _nearest_in_cone(wall.vertices, 1, x, 0.0, axis[0], axis[1], cos_a, 1.06)
                seen += empty < 0
    assert seen > 0  # beams with no vertex inside were hit (by their edge rays)
