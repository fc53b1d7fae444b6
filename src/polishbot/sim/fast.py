"""The plant's right-hand side in plain floats, for speed (the numpy one in ``plant.py`` is the
reference it is tested against, to 1e-12).

Per evaluation: the tool centre and its Jacobian from four sines and cosines, the wall's
nearest point by a walk that starts at the previous one (the tool moves a fraction of a
millimetre per step; a far jump falls back to the k-d tree), the contact and wall-mode forces,
and the generated ``forward_terms`` with a closed-form 3×3 solve.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any, cast

import numpy as np

from polishbot.environment import Surface
from polishbot.robot import RobotParams
from polishbot.robot import _dynamics_generated as gen
from polishbot.robot._sym3 import solve_sym3
from polishbot.sim.contact import ContactParams, WallModeParams

__all__ = ["CompiledRHS", "FastRHS"]

#: Longest walk along the wall's segments from the previous nearest one before the k-d tree.
MAX_WALK = 64
#: Observations (control samples) between two restarts of the walk from the k-d tree.
RESYNC_EVERY = 10


class FastRHS:
    """ẏ = f(y, u) for y = [d1, θ2, θ3, ḋ1, θ̇2, θ̇3, w, ẇ] as a list of floats."""

    def __init__(
        self,
        robot: RobotParams,
        surface: Surface,
        contact: ContactParams,
        wall: WallModeParams,
        spindle: float = 0.0,
    ) -> None:
        self.consts = robot.dynamics_constants
        self.l1, self.l2, self.l3, self.r = robot.l1, robot.l2, robot.l3, robot.r
        self.surface = surface
        self.n_seg = len(surface.vertices) - 1
        self.k, self.cn, self.mu, self.veps = (
            contact.stiffness,
            contact.damping,
            contact.friction,
            contact.slip_velocity,
        )
        self.ks, self.cs, self.ms = wall.stiffness, wall.damping, wall.modal_mass
        self.ws = spindle  # the tool's spin about its axis [rad/s]
        self.shell_rate = 0.0  # the deputy body's φ̇ [rad/s], held over a step
        # The wall moved along y by the shell's runout: Δy [m] at the step's start and its rate
        # [m/s] (Δy grows linearly through the step), and the time into the step [s].
        self.wall_shift = (0.0, 0.0)
        self._tau = 0.0
        self.moment = 0.0
        self.hint = -1
        self._observed = -1
        # Outputs of the last evaluation, for logging: normal force, penetration, slip, normal
        # (x, y) and tool centre (x, y).
        self.last = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.force = (0.0, 0.0, 0.0)
        # Out of the plane: the contact point's sliding v_z [m/s], the friction F_z on the tool [N]
        # and the torque its reaction puts on the shell about x [N·m].
        self.out_of_plane = (0.0, 0.0, 0.0)

    @cached_property
    def v(self) -> list[list[float]]:
        """The wall's vertices as lists of floats (the interpreter reads them faster)."""
        return cast("list[list[float]]", self.surface.vertices.tolist())

    @cached_property
    def _kd_tree(self) -> Any:
        """scipy's k-d tree of the wall's vertices, where the walk restarts."""
        from scipy.spatial import cKDTree

        return cKDTree(self.surface.vertices)

    @cached_property
    def t(self) -> list[list[float]]:
        """The wall's unit tangents at the vertices, as lists of floats."""
        return cast("list[list[float]]", self.surface.tangents.tolist())

    def _nearest(self, px: float, py: float, exact: bool = False) -> tuple[float, float, float, float]:
        """Return (qx, qy, nx, ny): the wall point nearest to (px, py) and the normal there.

        Walks from the previous nearest segment toward the one onto which (px, py) projects
        inside (a step or two per call: the tool moves a fraction of a millimetre per step),
        then checks the neighbours on both sides so that a vertex between two segments is
        found; a walk longer than ``MAX_WALK`` falls back to the k-d tree. The walk finds the
        nearest point of its stretch of wall; on a wall rougher than the tool (bumps whose radius
        of curvature is below the tool's distance) another stretch may be nearer, so with
        ``exact`` (every ``RESYNC_EVERY`` control samples, in :meth:`observe`) it starts from the
        k-d tree's nearest vertex instead.
        """
        v = self.v
        last = self.n_seg - 1
        i = self.hint
        if i < 0 or exact:
            _, idx = self._kd_tree.query((px, py))
            i = min(int(idx), last)
        came = 0
        for _ in range(MAX_WALK):
            ax, ay = v[i]
            bx, by = v[i + 1]
            ex, ey = bx - ax, by - ay
            u = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
            if u < 0.0 and i > 0 and came != 1:
                i, came = i - 1, -1
            elif u > 1.0 and i < last and came != -1:
                i, came = i + 1, 1
            else:
                break  # inside, at an end, or at a convex vertex (the walk would turn back)
        else:
            _, idx = self._kd_tree.query((px, py))
            i = min(int(idx), last)
        best = math.inf
        bi, bu = i, 0.0
        for j in range(max(i - 1, 0), min(i + 1, last) + 1):
            ax, ay = v[j]
            bx, by = v[j + 1]
            ex, ey = bx - ax, by - ay
            u = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
            u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            dx, dy = px - ax - u * ex, py - ay - u * ey
            d = dx * dx + dy * dy
            if d < best:
                best, bi, bu = d, j, u
        self.hint = bi
        ax, ay = v[bi]
        bx, by = v[bi + 1]
        t0, t1 = self.t[bi], self.t[bi + 1]
        tx, ty = t0[0] + bu * (t1[0] - t0[0]), t0[1] + bu * (t1[1] - t0[1])
        norm = math.sqrt(tx * tx + ty * ty)  # not hypot, whose last bit differs between libms
        tx, ty = tx / norm, ty / norm
        return ax + bu * (bx - ax), ay + bu * (by - ay), ty, -tx

    def __call__(self, y: list[float], u: tuple[float, float, float]) -> list[float]:
        d1, th2, th3, d1d, th2d, th3d, w, wd = y
        l2, l3 = self.l2, self.l3
        s2, c2, s3, c3 = math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3)
        fx, fy, fn = self._contact(y, s2, c2, s3, c3, False)
        # Generalized forces: motors (relative joints) plus Jᵀ F of the contact at the tool's
        # centre, and the friction's moment about the centre on the wrist (θ3 absolute).
        t1 = u[0] + fx
        t2 = u[1] - u[2] + (-l2 * s2) * fx + (l2 * c2) * fy
        t3 = u[2] + (-l3 * s3) * fx + (l3 * c3) * fy + self.moment
        m11, m12, m13, m22, m23, m33, h1, h2, h3 = gen.forward_terms_s(
            *self.consts, d1, th2, th3, d1d, th2d, th3d
        )
        a1, a2, a3 = solve_sym3(m11, m12, m13, m22, m23, m33, t1 - h1, t2 - h2, t3 - h3)
        wdd = (-self.ks * w - self.cs * wd - fn) / self.ms
        return [d1d, th2d, th3d, a1, a2, a3, wd, wdd]

    def _contact(
        self, y: list[float], s2: float, c2: float, s3: float, c3: float, exact: bool
    ) -> tuple[float, float, float]:
        """Return the contact force (F_x, F_y, F_n) [N] at state y; keep the details in ``last``."""
        d1, _, _, d1d, th2d, th3d, w, wd = y
        l2, l3 = self.l2, self.l3
        px = d1 + self.l1 + l2 * c2 + l3 * c3
        py = l2 * s2 + l3 * s3
        vx = d1d - l2 * s2 * th2d - l3 * s3 * th3d
        vy = l2 * c2 * th2d + l3 * c3 * th3d
        dy0, vyw = self.wall_shift
        dy = dy0 + vyw * self._tau
        qx, qy, nx, ny = self._nearest(px, py - dy, exact)
        qy += dy
        dist = (px - qx) * nx + (py - qy) * ny - w
        delta = self.r - dist
        fx = fy = fn = slip = fz = vz = 0.0
        self.moment = 0.0
        pcy = 0.0
        if delta > 0.0:
            vn = vx * nx + (vy - vyw) * ny - wd
            fn = self.k * delta - self.cn * vn
            if fn < 0.0:
                fn = 0.0
            tx, ty = -ny, nx
            # The contact point's sliding: the centre's less the tool's rotation (r θ̇3 along t̂);
            # a spindle adds its surface speed out of the plane (see polishbot.sim.contact).
            slip = vx * tx + (vy - vyw) * ty - self.r * th3d
            # Out of the plane: the spindle's surface, less the wall turning with the shell.
            pcy = py - self.r * ny
            vz = -self.shell_rate * pcy
            if self.ws > 0.0:
                vz -= self.ws * self.r * (c3 * ny - s3 * nx)
            root = math.sqrt(slip * slip + vz * vz + self.veps * self.veps)
            ft = -self.mu * fn * slip / root
            fz = -self.mu * fn * vz / root
            fx, fy = fn * nx + ft * tx, fn * ny + ft * ty
            self.moment = -self.r * ft
        self.last = (fn, delta, slip, nx, ny, px, py)
        self.force = (fx, fy, self.moment)
        self.out_of_plane = (vz, fz, -pcy * fz)
        return fx, fy, fn

    def observe(self, y: list[float]) -> tuple[float, float, float, float, float]:
        """Return (F_n [N], n̂_x, n̂_y, tool centre x, y [m]) at state y; ``force`` then holds the
        wall's force on the tool (F_x, F_y [N], friction included) and its moment about the tool
        centre [N·m]."""
        th2, th3 = y[1], y[2]
        s2, c2, s3, c3 = math.sin(th2), math.cos(th2), math.sin(th3), math.cos(th3)
        self._observed += 1
        self._tau = 0.0
        # Every RESYNC_EVERY samples the walk restarts from the k-d tree (see _nearest).
        self._contact(y, s2, c2, s3, c3, self._observed % RESYNC_EVERY == 0)
        fn, _, _, nx, ny, px, py = self.last
        return fn, nx, ny, px, py

    def step(self, y: list[float], u: tuple[float, float, float], dt: float, substeps: int) -> list[float]:
        """Return the state after dt seconds of RK4 in ``substeps`` steps, u held."""
        h = dt / substeps
        for i in range(substeps):
            t0 = i * h
            self._tau = t0
            k1 = self(y, u)
            self._tau = t0 + 0.5 * h
            k2 = self([a + 0.5 * h * b for a, b in zip(y, k1, strict=True)], u)
            k3 = self([a + 0.5 * h * b for a, b in zip(y, k2, strict=True)], u)
            self._tau = t0 + h
            k4 = self([a + h * b for a, b in zip(y, k3, strict=True)], u)
            y = [
                a + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)
            ]
        self._tau = 0.0
        return y


class CompiledRHS(FastRHS):
    """:class:`FastRHS` with its step and observation in compiled code
    (:mod:`polishbot.sim._plant_kernel`); the same interface and, to 1e-12, the same numbers
    (``tests/sim/test_kernel.py`` holds it against :class:`FastRHS`, its reference)."""

    def __init__(
        self,
        robot: RobotParams,
        surface: Surface,
        contact: ContactParams,
        wall: WallModeParams,
        spindle: float = 0.0,
    ) -> None:
        from polishbot.sim import _plant_kernel as kernel

        super().__init__(robot, surface, contact, wall, spindle)
        self._kernel = kernel
        self._P = kernel.pack(
            (self.l1, self.l2, self.l3, self.r), (self.k, self.cn, self.mu, self.veps),
            (self.ks, self.cs, self.ms), self.ws, self.consts,
        )  # fmt: skip
        self._V = np.ascontiguousarray(surface.vertices, dtype=np.float64)
        self._T = np.ascontiguousarray(surface.tangents, dtype=np.float64)
        self._hint = np.array([-1], dtype=np.int64)
        self._u = np.zeros(3)

    # The inputs the loop sets each sample live in the kernel's parameter array.
    @property
    def shell_rate(self) -> float:
        return float(self._P[12])

    @shell_rate.setter
    def shell_rate(self, value: float) -> None:
        if hasattr(self, "_P"):
            self._P[12] = value

    @property
    def wall_shift(self) -> tuple[float, float]:
        return float(self._P[13]), float(self._P[14])

    @wall_shift.setter
    def wall_shift(self, value: tuple[float, float]) -> None:
        if hasattr(self, "_P"):
            self._P[13], self._P[14] = value

    @property
    def hint(self) -> int:
        return int(self._hint[0]) if hasattr(self, "_hint") else -1

    @hint.setter
    def hint(self, value: int) -> None:
        if hasattr(self, "_hint"):
            self._hint[0] = value

    @staticmethod
    def _check(
        y: list[float], u: tuple[float, ...] | None = None, dt: float = 1.0, substeps: int = 1
    ) -> None:
        """Refuse what would read past the kernel's arrays (it does not check its bounds)."""
        if len(y) != 8:
            raise ValueError(f"the plant's state has 8 entries, not {len(y)}")
        if u is not None and len(u) != 3:
            raise ValueError(f"the motor forces are 3, not {len(u)}")
        if not (isinstance(substeps, int) and substeps >= 1) or not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(
                f"dt = {dt!r} must be finite and > 0 and substeps = {substeps!r} an integer >= 1"
            )

    def observe(self, y: list[float]) -> tuple[float, float, float, float, float]:
        """As :meth:`FastRHS.observe`, compiled."""
        self._check(y)
        self._observed += 1
        obs = self._kernel.observe(
            np.asarray(y, dtype=np.float64), self._P, self._V, self._T, self._hint,
            self._observed % RESYNC_EVERY == 0,
        ).tolist()  # fmt: skip
        fn, delta, slip, nx, ny, px, py, fx, fy, moment, vz, fz, torque = obs
        self.last = (fn, delta, slip, nx, ny, px, py)
        self.force = (fx, fy, moment)
        self.moment = moment
        self.out_of_plane = (vz, fz, torque)
        return fn, nx, ny, px, py

    def step(self, y: list[float], u: tuple[float, float, float], dt: float, substeps: int) -> list[float]:
        """As :meth:`FastRHS.step`, compiled."""
        self._check(y, u, dt, substeps)
        self._u[0], self._u[1], self._u[2] = u
        out: list[float] = self._kernel.step(
            np.asarray(y, dtype=np.float64), self._u, dt, substeps, self._P, self._V, self._T, self._hint
        ).tolist()
        return out
