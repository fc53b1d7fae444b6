"""The workpiece as a thin shell: its compliance and modes along the meridian, and the wall
they give the loop.

:func:`solve_shell` takes a :class:`ShellSpec` (the inner wall's meridian, the thickness of each
section, the material, the rings that hold it) and returns a :class:`ShellSolution`:

- the static normal compliance under a point load at every station of the meridian
  (:func:`polishbot.shell.revolution.point_compliance`);
- the lowest modes, their frequencies and mass-normalized shapes along the meridian at the
  angle of the load (:func:`polishbot.shell.revolution.harmonic_modes`).

The shell is axisymmetric and so are its supports, so neither depends on the angle about the
axis: the spiral's wall at any angle is the meridian's.

The wall in the loop (:meth:`ShellSolution.wall_at`) is, at each place, the modes that give the
largest parts φ_j(s)²/ω_j² of the static compliance c(s) there, each with its own driving-point
modal mass 1/φ_j(s)² and frequency and the stated damping, and the rest of c(s) following the
force quasi-statically: the compliances sum to c(s) exactly. The dominant mode is the one with
the largest part.

Solutions are cached per geometry (:mod:`polishbot.shell.cache`).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from polishbot.errors import ParameterError
from polishbot.shell import cache
from polishbot.shell.material import Material, check_material
from polishbot.shell.revolution import (
    SUPPORT_DOFS,
    Harmonics,
    Meridian,
    check_held,
    harmonic_modes,
    point_compliance,
)

__all__ = ["SUPPORT_KINDS", "ShellSolution", "ShellSpec", "check_spec_held", "solve_shell"]

Array = npt.NDArray[np.float64]
_log = logging.getLogger(__name__)
#: The kinds of ring a shell can be held by (see :class:`~polishbot.shell.revolution.Meridian`).
SUPPORT_KINDS = tuple(SUPPORT_DOFS)
#: The most modes kept, and the fewest (a shell with none below ``modes_max_hz`` keeps these).
MAX_MODES = 40
MIN_MODES = 6
#: The damping ratio of a wall integrated quasi-statically (:meth:`ShellSolution.wall_at`).
QUASI_STATIC_DAMPING = 0.7
#: The least share of the static compliance a mode gives where the wall in the loop takes it as
#: a mode of its own (:meth:`ShellSolution.wall_at`; less is integrated with the rest).
MODE_SHARE = 0.05
#: A version of the method, in every cache key: a change of the mechanics solves afresh.
METHOD = "revolution-harmonics-2"


@dataclass(frozen=True)
class ShellSpec:
    """What the shell's solve needs (SI).

    Attributes
    ----------
    s, points, tangents:
        The inner wall's meridian sampled densely: arc length (n,) [m], points (n, 2) (x along
        the axis, y the radius) [m], unit tangents (n, 2) (the tool's side on their right).
    section_s:
        The arc lengths where each section starts, and the end [m] (thickness per section).
    thickness:
        Each section's wall thickness [m].
    material:
        E, ν, ρ.
    supports:
        (x [m], kind) of each ring that holds the shell; kind one of :data:`SUPPORT_KINDS`.
    modes_max_hz:
        Modes up to this frequency are found (at most :data:`MAX_MODES`).
    """

    s: Array
    points: Array
    tangents: Array
    section_s: Array
    thickness: tuple[float, ...]
    material: Material
    supports: tuple[tuple[float, str], ...]
    modes_max_hz: float = 2000.0

    def __post_init__(self) -> None:
        check_material("shell.", self.material)
        if len(self.thickness) != len(self.section_s) - 1:
            raise ParameterError(
                "shell.thickness_m", list(self.thickness),
                f"must be one value, or one per section of the drawing ({len(self.section_s) - 1})",
            )  # fmt: skip
        radius = float(np.max(self.points[:, 1]))
        for t in self.thickness:
            if not (math.isfinite(t) and t > 0.0):
                raise ParameterError("shell.thickness_m", t, "must be finite and > 0")
            if t > radius / 10.0:
                raise ParameterError(
                    "shell.thickness_m", t,
                    f"must be at most a tenth of the radius ({radius / 10.0:g} m):"
                    " thicker is no longer a thin shell",
                )  # fmt: skip
        if not self.supports:
            raise ParameterError("shell.clamps", [], "must hold the shell somewhere (at least one ring)")
        x = self.points[:, 0]
        for at, kind in self.supports:
            if kind not in SUPPORT_KINDS:
                raise ParameterError("shell.clamps.kind", kind, f"must be one of {', '.join(SUPPORT_KINDS)}")
            if not (math.isfinite(at) and x.min() <= at <= x.max()):
                raise ParameterError(
                    "shell.clamps.at_x_m", at, f"must be on the part, in [{x.min():g}, {x.max():g}] m"
                )
        if not (math.isfinite(self.modes_max_hz) and self.modes_max_hz > 0.0):
            raise ParameterError("shell.modes_max_hz", self.modes_max_hz, "must be finite and > 0")

    def key(self) -> str:
        """Return the cache key of this geometry, material and holding."""
        return cache.key(
            METHOD, self.s, self.points, self.tangents, self.section_s, np.array(self.thickness),
            np.array([self.material.youngs_modulus, self.material.poisson_ratio, self.material.density]),
            repr(self.supports), self.modes_max_hz,
        )  # fmt: skip


@dataclass(frozen=True)
class ShellSolution:
    """The shell's compliance and modes along its meridian (SI).

    Attributes
    ----------
    s:
        The stations' arc length along the inner wall [m], shape (n,).
    compliance:
        The static normal compliance under a point load there [m/N], shape (n,).
    frequencies:
        The modes' frequencies, lowest first [Hz], shape (k,).
    harmonic:
        Each mode's number of circumferential waves n, shape (k,).
    shapes:
        Each mode's mass-normalized normal displacement at the stations, at the load's angle
        [m/√kg... i.e. 1/√kg], shape (k, n).
    harmonics:
        How many circumferential harmonics the compliance summed.
    seconds:
        How long the solve took [s] (0 when read from the cache).
    """

    s: Array
    compliance: Array
    frequencies: Array
    harmonic: npt.NDArray[np.int64]
    shapes: Array
    harmonics: int
    seconds: float = 0.0
    from_cache: bool = field(default=False, compare=False)

    def dominant(self) -> npt.NDArray[np.intp]:
        """Return each station's dominant mode: the index of the largest φ_j(s)²/ω_j²."""
        w2 = (2.0 * math.pi * self.frequencies) ** 2
        return np.argmax(self.shapes**2 / w2[:, None], axis=0)  # type: ignore[no-any-return]

    def wall_at(
        self, s: npt.ArrayLike, damping_ratio: float, quasi_static_above_hz: float, modes: int = 2
    ) -> tuple[Array, Array, Array, Array]:
        """Return the wall at arc lengths s along the inner wall as ``modes + 1`` oscillators
        driven by the same force: each one's compliance [m/N], angular frequency [rad/s] and
        damping ratio, shape (len(s), modes + 1) each, and the dominant mode's frequency [Hz],
        shape (len(s),).

        The first ``modes`` oscillators are the shell's modes that give the largest shares
        φ_j(s)²/ω_j² of the static compliance c(s) there, largest first, each at its own frequency
        and ``damping_ratio``: those below ``quasi_static_above_hz`` (the loop's Nyquist
        frequency; a force loop sampled there cannot ring a mode above it) that give at least
        :data:`MODE_SHARE` of c(s). A slot no such mode fills has zero compliance. The last
        oscillator is the rest of c(s) (the other modes, and the harmonics beyond the modes
        found), integrated as a mode at ``quasi_static_above_hz`` damped at ζ = 0.7: it follows
        the force quasi-statically (within 3 % in amplitude up to half that frequency), without
        the integration steps a stiffer mode would take. The compliances sum to c(s) exactly.

        Each station's shares and frequencies are interpolated linearly onto s, so a mode fades
        in where it begins to matter. The frequency returned is the shell's dominant mode's
        (the largest share, :meth:`dominant`), whatever the loop's rate."""
        ss = np.asarray(s, dtype=np.float64)
        total = np.exp(np.interp(ss, self.s, np.log(self.compliance)))
        omega = 2.0 * math.pi * self.frequencies
        share = self.shapes**2 / (omega**2)[:, None] / self.compliance[None, :]  # (k, stations)
        kept = (self.frequencies <= quasi_static_above_hz)[:, None] & (share >= MODE_SHARE)
        ranked = np.where(kept, share, -1.0)
        order = np.argsort(-ranked, axis=0, kind="stable")[:modes]  # (modes, stations)
        cols = np.arange(self.s.size)
        w_quasi = 2.0 * math.pi * quasi_static_above_hz
        z_quasi = max(damping_ratio, QUASI_STATIC_DAMPING)
        frac = np.zeros((ss.size, modes + 1))
        w = np.full((ss.size, modes + 1), w_quasi)
        zeta = np.full((ss.size, modes + 1), z_quasi)
        for slot in range(modes):
            j = order[slot]
            here = kept[j, cols]
            frac[:, slot] = np.interp(ss, self.s, np.where(here, share[j, cols], 0.0))
            w[:, slot] = np.interp(ss, self.s, np.where(here, omega[j], w_quasi))
            zeta[:, slot] = np.interp(ss, self.s, np.where(here, damping_ratio, z_quasi))
        moving = frac[:, :modes].sum(axis=1)
        over = moving > 1.0  # (the modes' shares can exceed the summed compliance by its tolerance)
        frac[over, :modes] /= moving[over, None]
        frac[:, modes] = np.maximum(1.0 - frac[:, :modes].sum(axis=1), 0.0)
        f = np.interp(ss, self.s, self.frequencies[self.dominant()])
        return total[:, None] * frac, w, zeta, f

    def arrays(self) -> dict[str, Array]:
        """Return the solution as named arrays (the cache's file)."""
        return {
            "s": self.s, "compliance": self.compliance, "frequencies": self.frequencies,
            "harmonic": self.harmonic.astype(np.float64), "shapes": self.shapes,
            "harmonics": np.array([float(self.harmonics)]),
        }  # fmt: skip

    @classmethod
    def from_arrays(cls, a: dict[str, Array]) -> ShellSolution:
        """Return the solution :meth:`arrays` gave."""
        return cls(
            a["s"], a["compliance"], a["frequencies"], a["harmonic"].astype(np.int64), a["shapes"],
            int(a["harmonics"][0]), 0.0, True,
        )  # fmt: skip


def meridian(spec: ShellSpec) -> tuple[Meridian, Array]:
    """Return the shell's mid-surface meridian as finite-element nodes, and each node's arc
    length along the inner wall [m].

    The mid-surface is the inner wall moved out by half the local thickness. Nodes are spaced
    a quarter of the bending length √(R t) (R the largest radius, t the thinnest section)
    between 1 and 8 mm, with a node at every section's start and at every support; a node
    on the axis is a pole."""
    t_min = min(spec.thickness)
    radius = float(np.max(spec.points[:, 1]))
    h = min(max(0.25 * math.sqrt(radius * t_min), 1e-3), 8e-3)
    length = float(spec.s[-1])
    n = max(math.ceil(length / h), 8)
    s_nodes = np.linspace(0.0, length, n + 1)
    x_w, y_w = spec.points[:, 0], spec.points[:, 1]
    support_s = []
    for at, _ in spec.supports:
        # the station whose x is at, nearest along the meridian (a support is a ring x = at)
        crossing = np.flatnonzero(np.diff(np.sign(x_w - at)) != 0)
        if crossing.size == 0:
            support_s.append(float(spec.s[int(np.argmin(np.abs(x_w - at)))]))
            continue
        i = int(crossing[0])
        f = (at - x_w[i]) / (x_w[i + 1] - x_w[i]) if x_w[i + 1] != x_w[i] else 0.0
        support_s.append(float(spec.s[i] + f * (spec.s[i + 1] - spec.s[i])))
    extra = np.concatenate([spec.section_s, support_s])
    # snap each extra station onto its nearest node rather than crowd two nodes together
    idx = np.clip(np.round(extra / (length / n)).astype(int), 0, n)
    s_nodes[idx] = np.clip(extra, 0.0, length)
    s_nodes = np.unique(s_nodes)
    px = np.interp(s_nodes, spec.s, x_w)
    py = np.interp(s_nodes, spec.s, y_w)
    tx = np.interp(s_nodes, spec.s, spec.tangents[:, 0])
    ty = np.interp(s_nodes, spec.s, spec.tangents[:, 1])
    norm = np.hypot(tx, ty)
    section = np.clip(np.searchsorted(spec.section_s, s_nodes, side="right") - 1, 0, len(spec.thickness) - 1)
    t_node = np.asarray(spec.thickness)[section]
    # the outward normal is the tangent's left (the tool's side is its right)
    x = px - 0.5 * t_node * ty / norm
    r = py + 0.5 * t_node * tx / norm
    pole = np.abs(py) <= 1e-6 * radius
    r[pole] = 0.0
    r = np.maximum(r, 0.0)
    mid_s = 0.5 * (s_nodes[:-1] + s_nodes[1:])
    sec_e = np.clip(np.searchsorted(spec.section_s, mid_s, side="right") - 1, 0, len(spec.thickness) - 1)
    supports = []
    for (_, kind), ss in zip(spec.supports, support_s, strict=True):
        supports.append((int(np.argmin(np.abs(s_nodes - ss))), kind))
    m = Meridian(
        x, r, np.asarray(spec.thickness)[sec_e], spec.material.youngs_modulus,
        spec.material.poisson_ratio, spec.material.density, tuple(supports),
    )  # fmt: skip
    return m, s_nodes


def check_spec_held(spec: ShellSpec) -> None:
    """Raise :class:`~polishbot.shell.revolution.ShellNotHeldError` if the spec's rings leave the
    shell free to move as a rigid body (before any solve: a few milliseconds)."""
    check_held(meridian(spec)[0])


def solve_shell(spec: ShellSpec, use_cache: bool = True) -> ShellSolution:
    """Return the shell's compliance and modes along its meridian, from the cache if this
    geometry was solved before (a new one is logged at INFO as it starts, with its size)."""
    key = spec.key()
    if use_cache:
        hit = cache.load(key)
        if hit is not None:
            return ShellSolution.from_arrays(hit)
    t0 = time.perf_counter()
    m, s_nodes = meridian(spec)
    _log.info(
        "solving the shell's compliance and modes, once for this geometry (%d nodes along the"
        " meridian; cached for the next run) …",
        m.nodes,
    )
    harm = Harmonics(m)
    check_held(m, harm)
    stations = np.arange(0, m.nodes, 2)
    if stations[-1] != m.nodes - 1:
        stations = np.append(stations, m.nodes - 1)
    held = {i for i, _ in m.supports}
    stations = np.array([int(i) for i in stations if int(i) not in held] or [0], dtype=np.intp)
    c, used = point_compliance(m, stations)
    normals = m.normals()[stations]
    found: list[tuple[float, int, Array]] = []
    for n in range(0, 200):
        w, vec = harmonic_modes(m, n, 4, harm)
        f = w / (2.0 * math.pi)
        for fj, vj in zip(f, vec, strict=True):
            found.append((float(fj), n, vj[stations, 0] * normals[:, 0] + vj[stations, 1] * normals[:, 1]))
        if n >= 4 and (not f.size or f[0] > spec.modes_max_hz):
            break
    found.sort(key=lambda mode: mode[0])
    # the modes up to modes_max_hz; a shell stiffer than that keeps its lowest few all the same
    kept = [mode for mode in found if mode[0] <= spec.modes_max_hz] or found[:MIN_MODES]
    freqs = [mode[0] for mode in kept]
    orders = [mode[1] for mode in kept]
    shapes = [mode[2] for mode in kept]
    order = np.argsort(freqs)[:MAX_MODES]
    sol = ShellSolution(
        s_nodes[stations], c, np.array(freqs)[order], np.array(orders, dtype=np.int64)[order],
        np.array(shapes)[order], used, time.perf_counter() - t0,
    )  # fmt: skip
    _log.info("solved the shell in %.1f s (%d harmonics, %d modes)", sol.seconds, used, sol.frequencies.size)
    if use_cache:
        cache.store(key, sol.arrays())
    return sol
