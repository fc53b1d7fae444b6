"""Surfaces: ground-truth queries, deviations, and profile files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from polishbot.environment import Deviations, Surface
from polishbot.errors import ParameterError
from polishbot.io import ProfileFileError, load_profile_csv, write_profile_csv

SHELL = Surface.shell()


def test_shell_queries() -> None:
    hit = SHELL.intersect_ray([0.5, 0.05], [0.0, 1.0])
    assert hit is not None and hit.distance == pytest.approx(0.263, abs=1e-12)
    s, q, d = SHELL.closest([0.5, 0.1])
    assert d == pytest.approx(0.213, abs=1e-9)
    np.testing.assert_allclose(q, [0.5, 0.313], atol=1e-9)
    assert math.degrees(float(SHELL.gamma(0.0))) == pytest.approx(90.0, abs=1e-9)
    assert float(SHELL.gamma(s)) == pytest.approx(0.0, abs=1e-12)
    assert SHELL.signed_distance([0.5, 0.1]) > 0 > SHELL.signed_distance([0.5, 0.4])
    assert SHELL.intersect_ray([0.5, 0.05], [0.0, -1.0]) is None


def test_tangents_match_the_chords() -> None:
    """Vertex tangents agree with the chord directions to O(h κ) (1 mm spacing, κ <= 12.8)."""
    chords = np.diff(SHELL.vertices, axis=0)
    chords /= np.linalg.norm(chords, axis=1, keepdims=True)
    mid = 0.5 * (SHELL.tangents[:-1] + SHELL.tangents[1:])
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    assert np.max(np.abs(np.einsum("ij,ij->i", chords, mid) - 1.0)) < 1e-5


def test_waviness_slopes_and_amplitude() -> None:
    wavy = Deviations(waviness_amplitude=0.003, waviness_wavelength=0.2, seed=1).apply(SHELL)
    s = np.linspace(0.45, 1.15, 3000)  # the cylinder
    slope = np.degrees(np.abs(wavy.gamma(s)))
    assert slope.max() == pytest.approx(math.degrees(math.atan(2 * math.pi * 0.003 / 0.2)), rel=0.02)
    dist = SHELL.signed_distance(wavy.point(s))
    assert np.max(np.abs(dist)) == pytest.approx(0.003, rel=0.02)


def test_bumps_step_and_mount_error() -> None:
    dev = Deviations(
        bumps=4, bump_height=0.002, step_at=0.8, step_height=0.001, offset_x=0.01, tilt=0.01, seed=3
    )
    real = dev.apply(SHELL)
    assert real.length > SHELL.length * 0.99
    d = SHELL.signed_distance(real.point(np.linspace(0.1, 1.5, 500)))
    assert np.all(np.isfinite(d)) and np.max(np.abs(d)) > 0.005
    same = Deviations(bumps=4, seed=3).apply(SHELL)
    again = Deviations(bumps=4, seed=3).apply(SHELL)
    np.testing.assert_array_equal(same.vertices, again.vertices)
    with pytest.raises(ParameterError, match="waviness_amplitude"):
        Deviations(waviness_amplitude=0.1, waviness_wavelength=0.2)


def test_the_narrowest_bumps_and_steps_stay_finite_and_narrower_ones_are_refused() -> None:
    """At the 0.1 mm floor of the widths, the tallest bumps and step give a finite wall with no
    floating-point fault; below it the width is refused by name."""
    narrow = {"bump_width": 1e-4, "step_width": 1e-4}
    dev = Deviations(bumps=50, bump_height=0.05, step_at=0.8, step_height=0.05, **narrow)
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow to 0 is fine
        real = dev.apply(SHELL)
    assert np.all(np.isfinite(real.vertices)) and np.all(np.isfinite(real.tangents))
    for key in ("bump_width", "step_width"):
        with pytest.raises(ValueError, match=key):
            Deviations(**{key: 9e-5})


def test_profile_csv_round_trip(tmp_path: Path) -> None:
    path = write_profile_csv(SHELL, tmp_path / "shell.csv")
    loaded = load_profile_csv(path)
    assert loaded.length == pytest.approx(SHELL.length, rel=1e-3)
    d = SHELL.signed_distance(loaded.point(np.linspace(0.05, 1.55, 200)))
    assert np.max(np.abs(d)) < 1e-4
    m = tmp_path / "m.csv"
    m.write_text("x_m,y_m\n0,0\n0.1,0.01\n0.2,0.015\n0.3,0.01\n0.4,0.0\n")
    assert load_profile_csv(m).length == pytest.approx(0.4, rel=0.01)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "line 1: the file is empty"),
        ("x_in,y_in\n1,2\n", "unknown columns"),
        ("x_mm,y_mm\n0,0\n1,1\n2,2\n", "at least 4"),
        ("x_mm,y_mm\n0,0\n1,1\nnan,2\n3,3\n4,4\n", "line 4: NaN"),
        ("x_mm,y_mm\n0,0\n1,1\nabc,2\n3,3\n4,4\n", "line 4: not a number"),
        ("x_mm,y_mm\n0,0\n10,0\n20,0\n10,0.1\n30,0\n", "folds back"),
        ("x_mm,y_mm\n0,0\n1,1,1\n", "line 3: expected 2 values"),
    ],
)
def test_bad_profiles_name_file_line_and_problem(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ProfileFileError, match=words) as info:
        load_profile_csv(path)
    assert "bad.csv" in str(info.value)


def test_missing_profile_file(tmp_path: Path) -> None:
    with pytest.raises(ProfileFileError, match="no such file"):
        load_profile_csv(tmp_path / "none.csv")


def test_the_wall_goes_on_past_the_poles_as_its_mirror_image() -> None:
    """Past a pole the meridian continues mirrored across the axis: continuous, the normal
    into the shell's inside; an end that is not square to the axis stays an end."""
    shell = Surface.shell(x0=0.5)
    closed = shell.past_poles(0.15)
    assert closed.length == pytest.approx(shell.length + 0.30, abs=2e-3)
    # The mirrored part lies below the axis; its points are the meridian's mirrored.
    p = closed.vertices[0]
    assert p[1] < 0 and abs(shell.signed_distance(np.array([p[0], -p[1]]))) < 1e-6
    # Continuity of the tangent through the pole, and the free side stays inside the shell.
    s_pole = float(closed.closest(shell.vertices[0])[0])
    t_before, t_after = closed.tangent(s_pole - 2e-3), closed.tangent(s_pole + 2e-3)
    assert float(np.dot(t_before, t_after)) > 0.999
    assert closed.signed_distance([0.7, 0.0]) > 0 and closed.signed_distance([0.7, -0.1]) > 0
    # A cut profile (a line) ends where it ends.
    line = Surface.from_function(lambda s: np.column_stack([s, np.full_like(s, 0.2)]), 1.0)
    assert line.past_poles(0.15).length == pytest.approx(line.length)


@pytest.mark.parametrize(
    "bad", [[0.5, float("nan")], [[0.5, 0.1], [float("inf"), 0.0]], [0.5, 0.1, 0.2], np.zeros((3, 3))]
)
def test_closest_refuses_points_that_are_not_finite_pairs(bad: object) -> None:
    with pytest.raises(ParameterError) as info:
        SHELL.closest(bad)
    assert info.value.field == "p"


def test_closest_is_the_nearest_point_of_the_segments_by_brute_force() -> None:
    rng = np.random.default_rng(12)
    pts = SHELL.point(rng.uniform(0.0, SHELL.length, 300)) + rng.normal(0.0, 0.01, (300, 2))
    s, q, d = SHELL.closest(pts)
    a, b = SHELL.vertices[:-1], SHELL.vertices[1:]
    ab = b - a
    for k in range(len(pts)):
        u = np.clip(np.sum((pts[k] - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        near = np.hypot(*(pts[k] - (a + u[:, None] * ab)).T).min()
        assert abs(d[k] - near) < 1e-12
        np.testing.assert_allclose(SHELL.point(s[k]), q[k], atol=1e-12)
        assert abs(np.hypot(*(pts[k] - q[k])) - d[k]) < 1e-15


@pytest.mark.parametrize("n", [4, 8, 9, 16, 17, 100, 1612])
def test_the_nearest_vertex_is_the_brute_forces_lowest_on_a_tie(n: int) -> None:
    from polishbot.environment.surface import _nearest_vertices

    rng = np.random.default_rng(n)
    u = np.linspace(0.0, 1.0, n)
    v = np.column_stack([u, 0.1 * np.sin(7.0 * u) + 0.01 * rng.normal(size=n)])  # a rough polyline
    chords = np.hypot(*np.diff(v, axis=0).T)
    wall = Surface(v, np.concatenate([[0.0], np.cumsum(chords)]), np.gradient(v, axis=0))
    near = v[rng.integers(0, len(v), 400)] + rng.normal(0.0, 0.002, (400, 2))
    far = rng.uniform(-2.0, 3.0, (400, 2))
    ordered = wall.point(np.linspace(0.0, wall.length, 400)) + 0.025 * wall.normal(
        np.linspace(0.0, wall.length, 400)
    )
    # Ties: the midpoints of chords (equidistant from two vertices), and the vertices themselves.
    ties = 0.5 * (v[:-1] + v[1:])
    for pts in (near, far, ordered, ties, v.copy(), np.vstack([far, near, ordered])):
        idx = np.empty(len(pts), dtype=np.int64)
        _nearest_vertices(v, *wall.circles(), np.ascontiguousarray(pts), idx)
        d2 = ((pts[:, None, :] - v[None, :, :]) ** 2).sum(axis=2)
        np.testing.assert_array_equal(idx, d2.argmin(axis=1))  # argmin: the first of equals
