"""A scan of a workpiece: the array carried along the true wall, the estimator's errors.

As in a scan of a new workpiece, the array's pose comes from the true surface: the mount's
swing centre o' travels at ``standoff`` from the wall along its normal, the mount's bisector
looking straight at the wall (φ = angle of −n̂); the array is translated, not turned, so sensor 1
keeps looking along +y. At each evaluation the estimator is asked where the bisector's ray meets
the wall — or, with ``lag`` > 0, where the ray along the normal from the point ``lag`` behind
on the wall meets it (a profile: there the echoes lie on both sides of the point, while ahead of
the bisector the beams reach only ~20 mm); the truth is that ray's first hit on the true surface
and γ there. With a lag, the last ``lag`` of the wall is not profiled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from pydantic import Field

from polishbot._model import FrozenModel
from polishbot.environment import Surface
from polishbot.errors import ParameterError
from polishbot.sensing.array import ArrayGeometry, ArrayPose, RangefinderArray, SensorSpec
from polishbot.sensing.estimator import EstimatorConfig, WallEstimator

__all__ = ["ScanConfig", "ScanResult", "scan_surface"]

Array = npt.NDArray[np.float64]


class ScanConfig(FrozenModel):
    """How the scan moves (SI)."""

    standoff: float = Field(0.2, gt=0, description="o' from the wall along its normal [m]")
    speed: float = Field(0.05, gt=0, description="travel speed along the wall [m/s]")
    dt: float = Field(0.001, gt=0, description="time step of the sensors' clocks [s]")
    eval_every: int = Field(10, ge=1, description="evaluate the estimate every N steps")
    margin: float = Field(0.0, ge=0, description="wall length skipped at each end [m]")
    lag: float = Field(
        0.0,
        ge=0,
        description="ask for the wall this far behind the array's point along the wall [m] (a profile "
        "with echoes on both sides); 0: at the mount's bisector, where the loop asks",
    )


@dataclass(frozen=True)
class ScanResult:
    """Samples of the scan (arrays over evaluations, SI) and summary errors."""

    t: Array
    s: Array
    true_point: Array
    est_point: Array
    true_gamma: Array
    est_gamma: Array
    distance_error: Array
    valid: npt.NDArray[np.bool_]
    stale: npt.NDArray[np.bool_]
    sigma_gamma: Array
    #: The estimates' own σ_d [m] (along the query ray).
    sigma_distance: Array
    faults: dict[str, int] = field(default_factory=dict)

    @property
    def gamma_error(self) -> Array:
        """Return est − true γ wrapped to (−π, π] [rad] (NaN where invalid)."""
        d = self.est_gamma - self.true_gamma
        return np.where(self.valid, np.arctan2(np.sin(d), np.cos(d)), np.nan)

    def summary(self) -> dict[str, object]:
        """Return the JSON summary of ``polishbot sense`` (degrees and mm at this edge)."""
        g = np.abs(self.gamma_error[self.valid])
        d = np.abs(self.distance_error[self.valid])
        return {
            "samples": int(self.valid.size),
            "valid_samples": int(self.valid.sum()),
            "gamma_rms_deg": float(np.degrees(np.sqrt(np.mean(g**2)))) if g.size else None,
            "gamma_max_deg": float(np.degrees(g.max())) if g.size else None,
            "distance_rms_mm": float(1e3 * np.sqrt(np.mean(d**2))) if d.size else None,
            "distance_max_mm": float(1e3 * d.max()) if d.size else None,
            "faults": dict(self.faults),
        }


def scan_surface(
    surface: Surface,
    sensor: SensorSpec | None = None,
    geometry: ArrayGeometry | None = None,
    config: ScanConfig | None = None,
    estimator: EstimatorConfig | None = None,
    seed: int = 0,
    blackout: tuple[float, float] | None = None,
    past_poles: float = 0.15,
    compiled: bool = True,
) -> ScanResult:
    """Return the scan of ``surface`` (see the module docstring).

    ``blackout`` = (t_start, t_end) [s] silences every sensor in that interval (a test of the
    estimator's stale handling). The sensors see the wall continued ``past_poles`` [m] beyond
    any end that is a pole (:meth:`~polishbot.environment.Surface.past_poles`), as on a real
    shell; the scan itself runs along ``surface``. ``compiled=False`` runs the rangefinders' and
    the estimator's kernels in the interpreter.
    """
    cfg = config or ScanConfig()
    geo = geometry or ArrayGeometry()
    spec = sensor or SensorSpec()
    array = RangefinderArray(surface.past_poles(past_poles), geo, spec, seed=seed, compiled=compiled)
    est = WallEstimator(
        estimator or EstimatorConfig(noise_std=max(spec.noise_std, 1e-4)),
        initial_gamma=float(surface.gamma(cfg.margin)),
        half_angle=spec.beam_half_angle,
        compiled=compiled,
    )
    s0, s1 = cfg.margin, surface.length - cfg.margin
    if cfg.lag >= s1 - s0:
        raise ParameterError("lag", cfg.lag, f"must be shorter than the wall scanned ({s1 - s0:.4g} m)")
    n_steps = int((s1 - s0) / (cfg.speed * cfg.dt))
    rows: dict[str, list[float]] = {
        k: [] for k in ("t", "s", "tx", "ty", "ex", "ey", "tg", "eg", "de", "sg", "sd")
    }
    valid: list[bool] = []
    stale: list[bool] = []
    for k in range(n_steps + 1):
        t = k * cfg.dt
        s = s0 + cfg.speed * t
        p = surface.point(s)
        n = surface.normal(s)
        centre = p + cfg.standoff * n
        look = -n
        pose = ArrayPose(
            joint_x=float(centre[0] - geo.l0),
            joint_y=float(centre[1] - geo.a),
            mount_angle=math.atan2(look[1], look[0]),
        )
        readings = array.step(t, pose)
        if blackout is not None and blackout[0] <= t < blackout[1]:
            readings = []
        if readings or k % cfg.eval_every == 0:
            est.update(readings, t)
        if k % cfg.eval_every:
            continue
        if cfg.lag > 0.0:
            if s - cfg.lag < s0:
                continue
            n_q = surface.normal(s - cfg.lag)
            centre, look = surface.point(s - cfg.lag) + cfg.standoff * n_q, -n_q
        truth = surface.intersect_ray(centre, look, 2.0)
        e = est.estimate(centre, look)
        if truth is None:
            continue
        rows["t"].append(t)
        rows["s"].append(truth.s)
        rows["tx"].append(float(truth.point[0]))
        rows["ty"].append(float(truth.point[1]))
        rows["tg"].append(float(surface.gamma(truth.s)))
        valid.append(e.valid)
        stale.append(e.stale)
        rows["ex"].append(e.point[0])
        rows["ey"].append(e.point[1])
        rows["eg"].append(e.gamma if e.valid else math.nan)
        rows["de"].append(e.distance - truth.distance if e.valid else math.nan)
        rows["sg"].append(e.sigma_gamma)
        rows["sd"].append(e.sigma_distance)
    a = {k: np.asarray(v, dtype=np.float64) for k, v in rows.items()}
    return ScanResult(
        t=a["t"],
        s=a["s"],
        true_point=np.column_stack([a["tx"], a["ty"]]),
        est_point=np.column_stack([a["ex"], a["ey"]]),
        true_gamma=a["tg"],
        est_gamma=a["eg"],
        distance_error=a["de"],
        valid=np.asarray(valid, dtype=bool),
        stale=np.asarray(stale, dtype=bool),
        sigma_gamma=a["sg"],
        sigma_distance=a["sd"],
        faults=dict(est.faults),
    )
