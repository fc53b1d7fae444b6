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
