"""A thin shell of revolution by finite elements in circumferential harmonics.

The shell's mid-surface is its meridian revolved about the x axis. Every load and displacement
is a Fourier series in the angle θ about the axis; on an axisymmetric shell with axisymmetric
supports the harmonics n = 0, 1, 2, … do not couple, so each is a one-dimensional problem along
the meridian (the method of Grafton & Strome, AIAA J. 1 (1963) 2342, extended to n ≥ 1 by
Percy, Pian, Klein & Navaratna, AIAA J. 3 (1965) 2138). The meridian is cut into conical
frustum elements:

- u (along the meridian) and v (around) linear, w (along the normal) cubic (Hermite), nodal
  dofs (U_r, U_x, v, w') with U_r, U_x the displacement's radial and axial parts;
- Sanders' strain–displacement relations for a cone (every rigid motion strains nothing:
  tests/shell/test_revolution.py), Hooke's law for an isotropic thin shell:
  membrane C = E t / (1 − ν²), bending D = E t³ / (12 (1 − ν²));
- consistent mass ρ t (u̇² + v̇² + ẇ²) (no rotary inertia).

A point load P along the normal at (s, θ = 0) has the same generalized force in every harmonic,
so the driving-point compliance is Σ_n n̂ᵀ K_n⁻¹ n̂, summed until it converges
(:func:`point_compliance`). The modes of harmonic n solve K_n φ = ω² M_n φ; with the factor π
(2π for n = 0) of ∫cos² nθ dθ inside K_n and M_n, φ is mass-normalized as a 3-D shape
φ(s) cos nθ (:func:`harmonic_modes`).

Why not a general-purpose solver here: CalculiX (through its input files) is the independent
check of this model in the tests, but it solves each load case of a 3-D shell mesh afresh, about
4 s each on a 9 500-node vessel on 2 cores, where this model's whole meridian costs well under
a second. docs/shell.md has the numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from polishbot.errors import PolishbotError, SolverError

__all__ = [
    "SUPPORT_DOFS",
    "Harmonics",
    "Meridian",
    "ShellNotHeldError",
    "check_held",
    "harmonic_modes",
    "point_compliance",
]

Array = npt.NDArray[np.float64]
#: The nodal dofs, in order: radial and axial displacement, circumferential, w' (the rotation).
DOF = ("u_r", "u_x", "v", "w_s")
#: The nodal dofs (indices into :data:`DOF`) each kind of supporting ring holds.
SUPPORT_DOFS = {"clamped": (0, 1, 2, 3), "pinned": (0, 1, 2), "diaphragm": (0, 2)}
#: Gauss–Legendre points per element (exact for the polynomial parts; the 1/r terms are smooth
#: inside an element).
GAUSS = 4


class ShellNotHeldError(PolishbotError, ValueError):
    """The supports leave the shell free to move as a rigid body (its stiffness is singular)."""


@dataclass(frozen=True)
class Meridian:
    """The shell's mid-surface meridian as nodes, and its elements' sections.

    Attributes
    ----------
    x, r:
        The nodes' axial and radial coordinates [m], shape (N,), in order along the meridian.
    thickness:
        Each element's wall thickness [m], shape (N − 1,).
    E, nu, rho:
        Young's modulus [Pa], Poisson's ratio, density [kg/m³].
    supports:
        (node index, kind) per supported ring; kind ``"clamped"`` (every dof held),
        ``"pinned"`` (the ring's translations held, free to rotate) or ``"diaphragm"`` (the
        radial and circumferential displacement held: the classical simply supported end).
    """

    x: Array
    r: Array
    thickness: Array
    E: float
    nu: float
    rho: float
    supports: tuple[tuple[int, str], ...]

    @property
    def nodes(self) -> int:
        """Return the number of nodes."""
        return int(self.x.size)

    def normals(self) -> Array:
        """Return each node's unit normal (n_r, n_x) pointing left of the meridian's direction
        (out of a vessel traversed pole to pole with the axis on its right), shape (N, 2): the
        mean of its elements' normals."""
        dx, dr = np.diff(self.x), np.diff(self.r)
        length = np.hypot(dx, dr)
        ne = np.stack([dx / length, -dr / length], axis=1)  # (n_r, n_x) = (x', −r')
        nn = np.zeros((self.nodes, 2))
        nn[:-1] += ne
        nn[1:] += ne
        return np.asarray(nn / np.linalg.norm(nn, axis=1, keepdims=True))


def _gauss() -> tuple[Array, Array]:
    xi, w = np.polynomial.legendre.leggauss(GAUSS)
    return 0.5 * (xi + 1.0), 0.5 * w


def _element_arrays(m: Meridian, n: float) -> tuple[Array, Array]:
    """Return every element's stiffness and mass per radian of θ in the nodal dofs
    (U_r, U_x, v, w'), shape (elements, 8, 8) each, for harmonic n."""
    x0, x1, r0, r1 = m.x[:-1], m.x[1:], m.r[:-1], m.r[1:]
    L = np.hypot(x1 - x0, r1 - r0)
    c = (r1 - r0) / L  # r' along the element
    s = (x1 - x0) / L  # x'; the normal is (n_r, n_x) = (s, −c)
    t = m.thickness
    C = m.E * t / (1.0 - m.nu**2)
    D = m.E * t**3 / (12.0 * (1.0 - m.nu**2))
    pts, wts = _gauss()
    ne = L.size
    K = np.zeros((ne, 8, 8))
    M = np.zeros((ne, 8, 8))
    nn = float(n)
    for xi, wq in zip(pts, wts, strict=True):
        r = r0 + xi * (r1 - r0)
        # Shape functions in the local dofs (u1, v1, w1, w1', u2, v2, w2, w2').
        Nu = np.zeros((ne, 8))
        Nv = np.zeros((ne, 8))
        Nw = np.zeros((ne, 8))
        du = np.zeros((ne, 8))
        dv = np.zeros((ne, 8))
        dw = np.zeros((ne, 8))
        ddw = np.zeros((ne, 8))
        Nu[:, 0], Nu[:, 4] = 1.0 - xi, xi
        Nv[:, 1], Nv[:, 5] = 1.0 - xi, xi
        du[:, 0], du[:, 4] = -1.0 / L, 1.0 / L
        dv[:, 1], dv[:, 5] = -1.0 / L, 1.0 / L
        h = (
            1 - 3 * xi**2 + 2 * xi**3,
            L * (xi - 2 * xi**2 + xi**3),
            3 * xi**2 - 2 * xi**3,
            L * (xi**3 - xi**2),
        )
        dh = ((-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / L, 3 * xi**2 - 2 * xi)
        ddh = ((-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L, (6 - 12 * xi) / L**2, (6 * xi - 2) / L)
        for k, col in enumerate((2, 3, 6, 7)):
            Nw[:, col], dw[:, col], ddw[:, col] = h[k], dh[k], ddh[k]
        rr = r[:, None]
        cc, ss = c[:, None], s[:, None]
        # Sanders' relations for a cone (θ-dependence cos nθ for u, w; sin nθ for v).
        eps_s = du
        eps_t = (nn * Nv + cc * Nu + ss * Nw) / rr
        gam = dv - cc * Nv / rr - nn * Nu / rr
        kap_s = -ddw
        kap_t = (nn * nn * Nw + nn * ss * Nv) / rr**2 - cc * dw / rr
        beta_t = (nn * Nw + ss * Nv) / rr
        beta_t_s = (nn * dw + ss * dv) / rr - cc * beta_t / rr
        phi_n = 0.5 * (dv + cc * Nv / rr + nn * Nu / rr)
        twist = beta_t_s - cc * beta_t / rr + nn * dw / rr + ss * phi_n / rr
        Cc, Dc = C[:, None, None], D[:, None, None]
        nu = m.nu

        def outer(a: Array, b: Array) -> Array:
            return a[:, :, None] * b[:, None, :]

        k_q = Cc * (
            outer(eps_s, eps_s) + outer(eps_t, eps_t) + nu * (outer(eps_s, eps_t) + outer(eps_t, eps_s))
        )
        k_q += Dc * (
            outer(kap_s, kap_s) + outer(kap_t, kap_t) + nu * (outer(kap_s, kap_t) + outer(kap_t, kap_s))
        )
        k_q += Cc * (1.0 - nu) / 2.0 * outer(gam, gam) + Dc * (1.0 - nu) / 2.0 * outer(twist, twist)
        m_q = (m.rho * t)[:, None, None] * (outer(Nu, Nu) + outer(Nv, Nv) + outer(Nw, Nw))
        jac = (wq * L * r)[:, None, None]
        K += k_q * jac
        M += m_q * jac
    # Local (u, v, w, w') to nodal (U_r, U_x, v, w'): u = c U_r + s U_x, w = s U_r − c U_x.
    T = np.zeros((ne, 8, 8))
    for o in (0, 4):
        T[:, o + 0, o + 0], T[:, o + 0, o + 1] = c, s
        T[:, o + 1, o + 2] = 1.0
        T[:, o + 2, o + 0], T[:, o + 2, o + 1] = s, -c
        T[:, o + 3, o + 3] = 1.0
    Tt = np.transpose(T, (0, 2, 1))
    return Tt @ K @ T, Tt @ M @ T


def _constraints(m: Meridian, n: int) -> scipy.sparse.csr_matrix:
    """Return T (full dofs = T · free dofs) for harmonic n: the supports' held dofs, v of n = 0
    (its torsion does not couple), and the conditions at a pole (a node on the axis) that keep
    the displacement single-valued there: n = 0 U_r = v = w' = 0; n = 1 U_x = 0, U_r + v = 0;
    n ≥ 2 all but w' held, and w' too."""
    nd = 4 * m.nodes
    held: set[int] = set()
    tied: dict[int, int] = {}  # dof → dof it equals minus (v = −U_r at a pole, n = 1)
    for node, kind in m.supports:
        held.update(4 * node + d for d in SUPPORT_DOFS[kind])
    for node in range(m.nodes):
        if n == 0:
            held.add(4 * node + 2)
        if m.r[node] > 0.0:
            continue
        b = 4 * node
        if n == 0:
            held.update((b, b + 2, b + 3))
        elif n == 1:
            held.add(b + 1)
            tied[b + 2] = b
        else:
            held.update((b, b + 1, b + 2, b + 3))
    free = [d for d in range(nd) if d not in held and d not in tied]
    col = {d: j for j, d in enumerate(free)}
    entries: list[tuple[int, int, float]] = []
    for d in range(nd):
        if d in col:
            entries.append((d, col[d], 1.0))
        elif d in tied and tied[d] in col:
            entries.append((d, col[tied[d]], -1.0))
    rows, cols, vals = (list(e) for e in zip(*entries, strict=True))
    return scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(nd, len(free)))


class Harmonics:
    """The shell's stiffness and mass, harmonic by harmonic, assembled once.

    The strains are polynomials of degree 2 in n, so an element's stiffness is one of degree 4:
    it is evaluated at n = 0…4 and its coefficients found, and K_n = π_n Σ_p n^p K_p for every
    n (π_n = ∫cos² nθ dθ: 2π for n = 0, π above). The mass does not depend on n."""

    def __init__(self, m: Meridian) -> None:
        self.meridian = m
        nd = 4 * m.nodes
        parts = [_element_arrays(m, float(n)) for n in range(5)]
        values = np.stack([k for k, _ in parts])  # (5, elements, 8, 8)
        coeffs = np.linalg.solve(np.vander(np.arange(5.0), 5, increasing=True), values.reshape(5, -1))
        ne = values.shape[1]
        idx = (4 * np.arange(ne))[:, None] + np.arange(8)[None, :]
        rows = np.repeat(idx, 8, axis=1).ravel()
        cols = np.tile(idx, (1, 8)).ravel()

        def assemble(data: Array) -> scipy.sparse.csr_matrix:
            return scipy.sparse.csr_matrix((data.ravel(), (rows, cols)), shape=(nd, nd))

        self._K = [assemble(cp) for cp in coeffs]
        self._M = assemble(parts[0][1])
        self._bands: dict[int, list[Array]] = {}
        self._reduced: dict[
            int, tuple[list[scipy.sparse.csc_matrix], scipy.sparse.csc_matrix, scipy.sparse.csr_matrix]
        ] = {}

    def _parts(
        self, n: int
    ) -> tuple[list[scipy.sparse.csc_matrix], scipy.sparse.csc_matrix, scipy.sparse.csr_matrix]:
        key = min(n, 2)  # the constraints are the same for every n ≥ 2
        if key not in self._reduced:
            T = _constraints(self.meridian, key)
            Kp = [(T.T @ K @ T).tocsc() for K in self._K]
            self._reduced[key] = (Kp, (T.T @ self._M @ T).tocsc(), T)
        return self._reduced[key]

    def matrices(
        self, n: int
    ) -> tuple[scipy.sparse.csc_matrix, scipy.sparse.csc_matrix, scipy.sparse.csr_matrix]:
        """Return (K_n, M_n, T): harmonic n's stiffness and mass over its free dofs, and the map
        T from the free dofs to the nodal ones (:func:`_constraints`)."""
        Kp, M, T = self._parts(n)
        theta = 2.0 * math.pi if n == 0 else math.pi
        K = Kp[0] + sum((float(n) ** p * Kp[p] for p in range(1, 5)), start=0 * Kp[0])
        return (theta * K).tocsc(), (theta * M).tocsc(), T

    def banded(self, n: int) -> tuple[Array, scipy.sparse.csr_matrix]:
        """Return (the upper band of K_n in LAPACK's layout, T) (:meth:`matrices`)."""
        key = min(n, 2)
        if key not in self._bands:
            Kp = self._parts(n)[0]
            # One pattern for all five, so that their bands line up.
            pattern = sum((abs(K) for K in Kp), start=0 * Kp[0]).tocsc()
            self._bands[key] = [_upper_band(K + 0.0 * pattern, pattern) for K in Kp]
        bands = self._bands[key]
        theta = 2.0 * math.pi if n == 0 else math.pi
        ab = bands[0] + sum(float(n) ** p * bands[p] for p in range(1, 5))
        return theta * ab, self._parts(n)[2]


def point_compliance(
    m: Meridian, nodes: npt.ArrayLike | None = None, *, tol: float = 1e-2, n_max: int = 2000
) -> tuple[Array, int]:
    """Return (c, harmonics): the static compliance under a point load along the normal at each
    of ``nodes`` (indices; None: every node) [m/N], and how many harmonics were summed; raise
    :class:`ShellNotHeldError` if the supports leave a rigid motion free.

    Far out (n well above r/√(R t)) a harmonic's part falls as n⁻³, the plate-like bending
    under the load, so the rest of the series after n is about c_n · n / 2: the sum stops when
    that rest is below ``tol`` of the sum at every node (measured against a tenth of the
    shell's largest compliance, as a node beside a clamp has next to none), and the rest is
    added; what is left is a small part of ``tol`` (tests/shell/test_revolution.py)."""
    at = np.arange(m.nodes) if nodes is None else np.asarray(nodes, dtype=np.intp)
    normals = m.normals()[at]
    total = np.zeros(at.size)
    cols = np.arange(at.size)
    F = np.zeros((4 * m.nodes, at.size))
    F[4 * at, cols] = normals[:, 0]
    F[4 * at + 1, cols] = normals[:, 1]
    h = Harmonics(m)
    for n in range(n_max + 1):
        ab, T = h.banded(n)
        Fr = np.asarray(T.T @ F)
        try:
            X = scipy.linalg.solveh_banded(ab, Fr, check_finite=False)
        except np.linalg.LinAlgError as exc:  # not positive definite: a rigid motion is free
            raise ShellNotHeldError(_free_motion(n)) from exc
        if not np.isfinite(X).all():
            raise ShellNotHeldError(_free_motion(n))
        cn = np.einsum("ij,ij->j", Fr, X)
        total += cn
        rest = cn * n / 2.0
        if n >= 8 and np.all(np.abs(rest) <= tol * np.maximum(total, 0.1 * total.max())):
            return total + rest, n + 1
    raise ShellNotHeldError(f"the point compliance did not converge in {n_max + 1} harmonics")


def _upper_band(K: scipy.sparse.csc_matrix, pattern: scipy.sparse.csc_matrix) -> Array:
    """Return the symmetric K's upper band in LAPACK's layout (``solveh_banded``'s ``ab``), as
    wide as ``pattern``'s."""
    coo = K.tocoo()
    up = coo.col >= coo.row
    i, j, v = coo.row[up], coo.col[up], coo.data[up]
    pc = pattern.tocoo()
    u = int(np.maximum(pc.col - pc.row, 0).max()) if pc.nnz else 0
    ab = np.zeros((u + 1, K.shape[0]))
    np.add.at(ab, (u + i - j, j), v)
    return ab


def _lowest(K: Any, M: Any, k: int, n: int, what: str, **kwargs: Any) -> Any:
    """Return ARPACK's ``k`` lowest eigenpairs of K x = ω² M x (shift-invert about a point just
    below zero: a free rigid motion is no pole), from a seeded start; raise :class:`SolverError`
    naming the solver and harmonic ``n`` if it fails (``what``: the shell's modes, or its holding)."""
    sigma = -((2.0 * math.pi * 0.1) ** 2)
    try:
        return scipy.sparse.linalg.eigsh(
            K, k=k, M=M, sigma=sigma, which="LM", v0=_start(K.shape[0]), **kwargs
        )
    except (scipy.sparse.linalg.ArpackError, RuntimeError, np.linalg.LinAlgError) as exc:
        raise SolverError(
            f"the shell's {what}: SciPy's ARPACK (eigsh, shift-invert) failed on harmonic n = {n}"
            f" ({exc}); a lower shell.modes_max_hz may help"
        ) from exc


def _start(size: int) -> Array:
    """Return ARPACK's starting vector, seeded: left to ARPACK it is random, and a mode's shape
    (and so the dominant mode where two give nearly the same share) would differ run to run."""
    return np.random.default_rng(0).standard_normal(size)


def check_held(m: Meridian, harmonics: Harmonics | None = None) -> None:
    """Raise :class:`ShellNotHeldError` if the supports leave a rigid motion free: a mode of
    harmonic 0 or 1 (the only ones with rigid motions) below 0.1 Hz."""
    h = harmonics or Harmonics(m)
    for n in (0, 1):
        K, M, _ = h.matrices(n)
        if K.shape[0] == 0:
            continue
        k = min(2, K.shape[0] - 1)
        if k < 1:
            continue
        w2 = _lowest(K, M, k, n, "holding", return_eigenvectors=False)
        if float(np.min(w2)) < (2.0 * math.pi * 0.1) ** 2:
            raise ShellNotHeldError(_free_motion(n))


def _free_motion(n: int) -> str:
    what = {0: "slide along its axis", 1: "translate across or tilt about its axis"}
    return (
        f"shell.clamps: the rings leave the shell free to {what.get(n, 'move')} (its harmonic n = {n} has"
        " a rigid motion): hold it by a clamped or pinned ring (a diaphragm leaves it free along the axis)"
    )


def harmonic_modes(
    m: Meridian, n: int, count: int, harmonics: Harmonics | None = None
) -> tuple[Array, Array]:
    """Return (ω [rad/s], shapes): harmonic n's lowest ``count`` modes and their mass-normalized
    shapes as nodal dofs (U_r, U_x, v, w') per node, shape (count, N, 4); rigid motions
    (ω below 2π·0.1 Hz) left out."""
    K, M, T = (harmonics or Harmonics(m)).matrices(n)
    size = K.shape[0]
    k = min(count + 2, size - 2)
    if size <= 60:
        w2, vec = scipy.linalg.eigh(K.toarray(), M.toarray())
        w2, vec = w2[:k], vec[:, :k]
    else:
        w2, vec = _lowest(K, M, k, n, "modes")
    order = np.argsort(w2)
    w2, vec = w2[order], vec[:, order]
    keep = w2 > (2.0 * math.pi * 0.1) ** 2
    w2, vec = w2[keep][:count], vec[:, keep][:, :count]
    full = np.asarray(T @ vec).T.reshape(-1, m.nodes, 4)
    # Mass-normalize (eigsh's vectors are M-orthonormal already; this fixes the sign too).
    for j in range(full.shape[0]):
        mj = float(vec[:, j] @ (M @ vec[:, j]))
        full[j] /= math.sqrt(mj)
        big = np.argmax(np.abs(full[j, :, :2]).sum(axis=1))
        if full[j, big, 0] + full[j, big, 1] < 0:
            full[j] = -full[j]
    return np.sqrt(w2), full
