"""The shell of revolution's finite elements against what nobody here wrote: rigid motions strain
nothing; Reissner's point-loaded spherical cap; the Donnell–Mushtari frequencies of a simply
supported cylinder (Leissa, Vibration of Shells, NASA SP-288 (1973) §2.3; Soedel, Vibrations of
Shells and Plates, §5.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.shell.revolution import (
    Harmonics,
    Meridian,
    ShellNotHeldError,
    _element_arrays,
    harmonic_modes,
    point_compliance,
)

E, NU, RHO = 210e9, 0.3, 7850.0


def hemisphere(R: float, t: float, nodes: int = 200, E: float = E, nu: float = NU) -> Meridian:
    """A hemisphere, pole at x = 0, its rim (x = R) clamped."""
    a = np.linspace(0.0, math.pi / 2.0, nodes)
    held = ((nodes - 1, "clamped"),)
    return Meridian(R * (1 - np.cos(a)), R * np.sin(a), np.full(nodes - 1, t), E, nu, RHO, held)


def cylinder(R: float, L: float, t: float, nodes: int = 201) -> Meridian:
    """A cylinder held by shear diaphragms at both ends (radial and circumferential displacement
    zero; axial displacement and rotation free): the classical simply supported ends."""
    x = np.linspace(0.0, L, nodes)
    held = ((0, "diaphragm"), (nodes - 1, "diaphragm"))
    return Meridian(x, np.full(nodes, R), np.full(nodes - 1, t), E, NU, RHO, held)


def reissner(R: float, t: float, E: float = E, nu: float = NU) -> float:
    """Reissner's point-load compliance of a shallow spherical shell [m/N]."""
    return math.sqrt(3.0 * (1.0 - nu**2)) / 4.0 * R / (E * t**2)


def donnell_hz(R: float, L: float, t: float, n: int, m: int) -> float:
    """The lowest root of the Donnell–Mushtari frequency determinant of a simply supported
    cylinder, mode (m axial half-waves, n circumferential waves) [Hz]."""
    lam = m * math.pi * R / L
    k = t**2 / (12.0 * R**2)
    A = np.array(
        [
            [lam**2 + (1 - NU) / 2 * n**2, (1 + NU) / 2 * lam * n, NU * lam],
            [(1 + NU) / 2 * lam * n, (1 - NU) / 2 * lam**2 + n**2, n],
            [NU * lam, n, 1 + k * (lam**2 + n**2) ** 2],
        ]
    )
    omega2 = float(np.linalg.eigvalsh(A).min())  # Ω² = ρ(1 − ν²)R²ω²/E
    return math.sqrt(omega2 * E / (RHO * (1 - NU**2) * R**2)) / (2 * math.pi)


@pytest.mark.parametrize("n", [0, 1, 2, 5])
def test_a_rigid_motion_strains_nothing(n: int) -> None:
    # A cone's element, its nodes moved rigidly: translation along the axis (n = 0), across it
    # and a tilt (n = 1); for n >= 2 no rigid motion exists, and the energy of any must be > 0.
    m = Meridian(np.array([0.0, 0.05]), np.array([0.2, 0.23]), np.array([0.003]), E, NU, RHO, ())
    K = _element_arrays(m, float(n))[0][0]
    x, r = m.x, m.r
    motions = []
    if n == 0:
        motions.append(np.array([0, 1, 0, 0, 0, 1, 0, 0], dtype=float))  # (U_r, U_x, v, w') per node
    if n == 1:
        motions.append(np.array([1, 0, -1, 0, 1, 0, -1, 0], dtype=float))  # across the axis
        # a tilt about a line across the axis: U_r = x, U_x = −r, v = −x; the rotation w' = 1
        motions.append(np.array([x[0], -r[0], -x[0], 1.0, x[1], -r[1], -x[1], 1.0]))
    for q in motions:
        assert abs(q @ K @ q) <= 1e-9 * np.abs(K).max() * (q @ q), (n, q @ K @ q)
    if n >= 2:
        w = np.linalg.eigvalsh(K)
        assert w[0] > -1e-9 * w[-1]


@pytest.mark.parametrize(("R", "t", "material"), [(0.3, 0.003, (210e9, 0.3)), (0.5, 0.002, (69e9, 0.33))])
def test_the_pole_of_a_clamped_hemisphere_follows_reissner(
    R: float, t: float, material: tuple[float, float]
) -> None:
    # Reissner's shallow-shell solution holds where the load is far (in bending lengths √(Rt))
    # from the rim: at the pole and near it. Tolerance 3 %: shallow-shell theory itself is
    # exact to O(√(t/R)) (1.4 % at R/t = 100, measured 1.4 %).
    E_, nu = material
    m = hemisphere(R, t, E=E_, nu=nu)
    c, _ = point_compliance(m, [0, 20])
    assert c[0] == pytest.approx(reissner(R, t, E_, nu), rel=0.03)
    assert c[1] == pytest.approx(reissner(R, t, E_, nu), rel=0.03)  # 0.16 rad from the pole


def test_doubling_the_thickness_divides_the_compliance_by_four() -> None:
    # The point stiffness of a shell is ∝ E t²/R: t doubled, the compliance ÷ 4 (within the
    # shallow-shell correction, O(√(t/R))); a model with t where t² belongs gives ÷ 2.
    thin, _ = point_compliance(hemisphere(0.3, 0.002), [0])
    thick, _ = point_compliance(hemisphere(0.3, 0.004), [0])
    assert thin[0] / thick[0] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize(("L", "t"), [(0.85, 0.003), (0.5, 0.0015)])
def test_a_simply_supported_cylinder_rings_at_the_donnell_frequencies(L: float, t: float) -> None:
    # Each harmonic's lowest mode against the Donnell–Mushtari determinant (m = 1). Donnell's
    # shallow approximation overestimates at few waves (by ~1/n²); Sanders' theory, used here,
    # is the better one there. Tolerance: 10 % for n >= 3, and the cylinder's lowest frequency
    # (over n) within 5 %.
    R = 0.3
    m = cylinder(R, L, t)
    h = Harmonics(m)
    fe, closed = [], []
    for n in range(2, 16):
        w, shapes = harmonic_modes(m, n, 1, h)
        fe.append(float(w[0]) / (2 * math.pi))
        closed.append(donnell_hz(R, L, t, n, 1))
        if n >= 3:
            assert fe[-1] == pytest.approx(closed[-1], rel=0.10), n
        assert shapes.shape == (1, m.nodes, 4)
    assert min(fe) == pytest.approx(min(closed), rel=0.05)
    assert int(np.argmin(fe)) == int(np.argmin(closed))


def test_the_modes_are_mass_normalized() -> None:
    m = cylinder(0.3, 0.85, 0.003)
    h = Harmonics(m)
    w, shapes = harmonic_modes(m, 4, 3, h)
    K, M, T = h.matrices(4)
    # back to the free dofs (T has one 1 per free dof's row) to form φᵀ M φ and φᵀ K φ
    for j in range(3):
        q = np.asarray(T.T @ shapes[j].reshape(-1))
        assert q @ (M @ q) == pytest.approx(1.0, rel=1e-9)
        assert q @ (K @ q) == pytest.approx(w[j] ** 2, rel=1e-6)


def test_a_shell_held_nowhere_is_refused() -> None:
    x = np.linspace(0.0, 0.5, 30)
    m = Meridian(x, np.full(30, 0.3), np.full(29, 0.003), E, NU, RHO, ())
    with pytest.raises(ShellNotHeldError, match="free to slide along its axis"):
        point_compliance(m)
