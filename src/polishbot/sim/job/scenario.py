"""Scenarios of the closed-loop job: validated TOML (unknown keys are errors; SI, units in the
key names or comments). ``default_scenario.toml`` in this package is the embedded default."""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Sequence
from importlib.resources import files
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_serializer, model_validator

from polishbot import plugins
from polishbot._model import FrozenModel, below_nyquist
from polishbot.environment import Deviations
from polishbot.errors import ParameterError
from polishbot.geometry import Path, shell_inner_wall_path
from polishbot.robot import RobotParams
from polishbot.robot.model_error import ModelError
from polishbot.sensing import ArrayGeometry, EstimatorConfig, SensorSpec
from polishbot.shell import SUPPORT_KINDS
from polishbot.shell.material import Material
from polishbot.sim.job.cell import PRESETS, CellConfig, under_preset
from polishbot.sim.job.scan import ScanConfig
from polishbot.sim.loop.blocks.deputy import DeputyParams
from polishbot.sim.loop.blocks.force_sensor import ForceSensorConfig
from polishbot.sim.plant.actuators import ActuatorsConfig
from polishbot.sim.plant.contact import ContactParams
from polishbot.sim.plant.wall import WallModeParams

__all__ = [
    "ApproachConfig",
    "ControlConfig",
    "CoverageConfig",
    "PlanningConfig",
    "RetractConfig",
    "Scenario",
    "SensingConfig",
    "ShellConfig",
    "SimulationConfig",
    "SupervisorConfig",
    "ToolConfig",
    "WorkpieceConfig",
    "default_scenario_text",
    "embedded_scenario_text",
    "on_cell",
]


#: Bounded elements of the tuples below: a time [s]; a joint margin [m or rad]; an x of the
#: envelope [m]; a feed [m/s].
Seconds = Annotated[float, Field(ge=0, le=1e4, allow_inf_nan=False)]
Margin = Annotated[float, Field(ge=0, le=0.5, allow_inf_nan=False)]
Metres = Annotated[float, Field(ge=-10.0, le=10.0, allow_inf_nan=False)]
Feed = Annotated[float, Field(gt=0, le=2.0, allow_inf_nan=False)]


#: A shell's wall thickness [m] (a tenth of the part's radius at most: ShellSpec's rule).
Thickness = Annotated[float, Field(gt=0, le=0.2, allow_inf_nan=False)]


class ClampConfig(FrozenModel):
    """A ring that holds the shell: at x [m] (the arm's frame), and how."""

    at_x_m: float = Field(ge=-10.0, le=10.0, allow_inf_nan=False)
    kind: str = "clamped"

    @field_validator("kind")
    @classmethod
    def _kind(cls, value: str) -> str:
        if value not in SUPPORT_KINDS:
            # (no key of its own: the error's place names it, shell.clamps.N.kind)
            raise ParameterError("", value, f"must be one of {', '.join(SUPPORT_KINDS)}")
        return value


class ShellConfig(FrozenModel):
    """The shell: the drawing "shell"'s geometry (two ellipsoidal heads and a cylinder), and the
    real part's wall as a thin shell. With ``thickness_m`` the wall under the tool is the
    shell's (:mod:`polishbot.shell`: its compliance and modes along the meridian, from the
    thickness, the material and the rings that hold it); without, the one ``[wall_mode]``."""

    radius_m: float = Field(0.313, ge=0.02, le=2.0, allow_inf_nan=False)
    cylinder_length_m: float = Field(0.850, gt=0, le=10.0, allow_inf_nan=False)
    x0_m: float = Field(0.5, ge=-10.0, le=10.0, allow_inf_nan=False)
    head_depth_m: float | None = Field(None, gt=0, le=2.0, allow_inf_nan=False)
    thickness_m: Thickness | tuple[Thickness, ...] | None = None
    material: str = "steel"
    youngs_modulus_Pa: float | None = Field(None, gt=0, le=1e13, allow_inf_nan=False)
    poisson_ratio: float | None = Field(None, gt=-1.0, lt=0.5, allow_inf_nan=False)
    density_kg_m3: float | None = Field(None, gt=0, le=1e5, allow_inf_nan=False)
    clamps: tuple[ClampConfig, ...] | None = None
    damping_ratio: float = Field(0.02, ge=0, lt=1, allow_inf_nan=False)
    modes_max_hz: float = Field(2000.0, gt=0, le=1e5, allow_inf_nan=False)

    @model_validator(mode="after")
    def _material(self) -> ShellConfig:
        from polishbot.shell.material import MATERIALS

        if self.material not in MATERIALS:
            raise ParameterError("material", self.material, f"must be one of {', '.join(MATERIALS)}")
        # (E, ν and ρ given here are bounded by their fields; a preset's are valid)
        # (the thin-shell rule and the rings' places are checked against the real part, the
        # drawing file's or this section's: polishbot.shell.ShellSpec, before any work)
        return self

    @property
    def head_depth(self) -> float:
        """Return each head's depth [m] (``head_depth_m``; default radius/2, a 2:1 head)."""
        return self.radius_m / 2.0 if self.head_depth_m is None else self.head_depth_m

    @property
    def solid(self) -> Material:
        """Return the material: the preset, with each value given here in its place."""
        from polishbot.shell.material import MATERIALS

        base = MATERIALS[self.material]
        return Material(
            base.youngs_modulus if self.youngs_modulus_Pa is None else self.youngs_modulus_Pa,
            base.poisson_ratio if self.poisson_ratio is None else self.poisson_ratio,
            base.density if self.density_kg_m3 is None else self.density_kg_m3,
        )

    def path(self) -> Path:
        """Return the drawing "shell"'s inner-wall meridian, pole to pole."""
        return shell_inner_wall_path(self.radius_m, self.cylinder_length_m, self.head_depth, self.x0_m)

    @property
    def thicknesses(self) -> tuple[float, ...] | None:
        """Return the thickness per section as given (one value: for every section), or None."""
        if self.thickness_m is None:
            return None
        return (self.thickness_m,) if isinstance(self.thickness_m, float) else tuple(self.thickness_m)


class WorkpieceConfig(FrozenModel):
    """What the robot is told of the workpiece: ``drawing`` is ``"shell"`` (the ``[shell]``
    section), the path of a profile file (``.csv`` or ``.dxf``, read by
    :func:`polishbot.io.load_drawing`), or ``"unknown"``: the job scans the wall first. The
    optional envelope (x range and largest radius, [m]) narrows the scan."""

    drawing: str = Field("shell", min_length=1)
    dxf_layer: str | None = None
    corner_radius_m: float = Field(0.05, gt=0, le=1.0, allow_inf_nan=False)
    envelope_x_m: tuple[Metres, Metres] | None = None
    envelope_radius_m: float | None = Field(None, gt=0, le=5.0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _envelope(self) -> WorkpieceConfig:
        if self.envelope_x_m is not None:
            lo, hi = self.envelope_x_m
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError("envelope_x_m", [lo, hi], "must be [min, max] with min < max")
        return self

    @property
    def is_file(self) -> bool:
        """Return whether the drawing names a file (not "shell" nor "unknown")."""
        return self.drawing not in ("shell", "unknown")


class PlanningConfig(FrozenModel):
    """The feed along the drawing: each section at ``feed_curved_m_s`` if it curves, at
    ``feed_straight_m_s`` if it is straight (its tangent turns by less than 0.2 rad per metre of
    it: a cylinder, even where a spline through a CSV profile carries a sliver of the next
    knuckle or a measured profile wiggles within its uncertainty), unless ``feeds_m_s`` gives one
    feed per section."""

    planner: Literal["scurve", "trapezoid", "stop"] = "scurve"
    feeds_m_s: tuple[Feed, ...] | None = None
    feed_curved_m_s: float = Field(0.05, gt=0, le=2.0, allow_inf_nan=False)
    feed_straight_m_s: float = Field(0.075, gt=0, le=2.0, allow_inf_nan=False)
    amax_m_s2: float = Field(1.0, gt=0, le=100.0, allow_inf_nan=False)
    jmax_m_s3: float = Field(20.0, gt=0, le=1e5, allow_inf_nan=False)

    @model_validator(mode="after")
    def _feeds(self) -> PlanningConfig:
        if self.feeds_m_s is not None:
            if not self.feeds_m_s:
                raise ValueError("feeds_m_s must hold at least one feed")
            if not all(math.isfinite(f) and 0 < f <= 2.0 for f in self.feeds_m_s):
                raise ValueError("feeds_m_s must all be finite, > 0 and at most 2 m/s")
        return self

    def section_feeds(self, curvatures: Sequence[float]) -> tuple[float, ...]:
        """Return the feed of each section [m/s] from each one's mean curvature (net turn over
        length) [1/m] (see the class)."""
        if self.feeds_m_s is not None:
            if len(self.feeds_m_s) == 1:
                return self.feeds_m_s * len(curvatures)
            if len(self.feeds_m_s) != len(curvatures):
                raise ParameterError(
                    "planning.feeds_m_s",
                    list(self.feeds_m_s),
                    f"must hold one feed, or one per section of the drawing ({len(curvatures)})",
                )
            return self.feeds_m_s
        straight, curved = self.feed_straight_m_s, self.feed_curved_m_s
        return tuple(straight if k < STRAIGHT_CURVATURE else curved for k in curvatures)


#: A section whose largest |κ| is below this [1/m] (a radius of curvature above 5 m) is straight.
STRAIGHT_CURVATURE = 0.2


class ToolConfig(FrozenModel):
    """The polishing tool: its spindle about its own axis [rpm] (0: a sliding pad). A spherical
    tool spun about its axis has no surface speed where the axis meets the wall: the spindle adds
    ω_s·r·sin φ out of the arm's plane, φ the tool axis's tilt from the normal
    (:mod:`polishbot.sim.plant.contact`)."""

    spindle_rpm: float = Field(0.0, ge=0, le=30000.0, allow_inf_nan=False)
    #: Preston's coefficient k_p [m²/N = 1/Pa]: the depth removed grows at k_p·p·|v_rel|
    #: (:mod:`polishbot.sim.coverage.removal`). Measure it: one straight pass at force F removes
    #: D₀ = k_p·3F/(4a) on its centre line.
    preston_m2_N: float = Field(1e-10, gt=0, le=1e-6, allow_inf_nan=False)


#: The most bite the force loop may command beyond its base [m]: u_max · force_gain_m.
MAX_BITE_AUTHORITY = 0.05


class ControlConfig(FrozenModel):
    """The force loop: which controller, its set point and authority, each registered
    controller's own keys (``[control.<name>]``, ``-`` as ``_``: ``pid``, ``hsic``,
    ``extended_hsic`` and the plugins', :mod:`polishbot.plugins`; so that ``--controller``
    switches to gains chosen for that controller), and the joints' computed-torque bandwidth."""

    controller: str = Field("hsic", min_length=1, description="a registered controller")
    desired_force_N: float = Field(20.0, gt=0, le=1000.0, allow_inf_nan=False)
    u_max: float = Field(20.0, gt=0, le=1e6, allow_inf_nan=False)
    force_gain_m: float = Field(1e-4, gt=0, le=0.1, allow_inf_nan=False)
    joint_bandwidth_Hz: float = Field(15.0, gt=0, le=500.0, allow_inf_nan=False)
    joint_control: Literal["computed-torque", "pid", "pid+feedforward"] = "computed-torque"
    #: The joint loops feed the joints' Coulomb friction forward, as the controller believes it
    #: (``[actuators]`` over 1 + ``[model_error] friction``).
    friction_feedforward: bool = False
    #: Each registered controller's keys, by its name (its section in the file).
    settings: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _sections(cls, data: Any) -> Any:
        return registered_sections(data, plugins.controllers(), "settings")

    @model_serializer(mode="wrap")
    def _flat(self, handler: Any) -> dict[str, Any]:
        return flatten_sections(handler(self), plugins.controllers())

    @classmethod
    def sections(cls) -> dict[str, type[FrozenModel]]:
        """Return the registered controllers' sections (``[control.<section>]``) and their models."""
        return {r.section: r.config for r in plugins.controllers().values()}

    @model_validator(mode="after")
    def _authority(self) -> ControlConfig:
        names = plugins.controllers()
        if self.controller not in names:
            raise ParameterError("controller", self.controller, f"must be one of {', '.join(names)}")
        if self.u_max * self.force_gain_m > MAX_BITE_AUTHORITY:
            raise ParameterError(
                "force_gain_m",
                self.force_gain_m,
                f"with u_max = {self.u_max:g} gives the force loop"
                f" {self.u_max * self.force_gain_m * 1e3:.3g} mm of bite;"
                f" u_max · force_gain_m must be at most {MAX_BITE_AUTHORITY * 1e3:g} mm",
            )
        return self

    def gains(self, name: str | None = None) -> Any:
        """Return the keys of the controller ``name`` (default: the one in use)."""
        return self.settings[name or self.controller]

    def with_gains(self, name: str, **changes: Any) -> ControlConfig:
        """Return a copy with controller ``name``'s keys changed (validated)."""
        return self.replace(settings={**self.settings, name: self.settings[name].replace(**changes)})

    @property
    def thresholds(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """Return the active controller's (e, Δe) thresholds [N], or None if it has none."""
        g = self.gains()
        if not hasattr(g, "e_thresholds_N"):
            return None
        return g.e_thresholds_N, g.de_thresholds_N


def registered_sections(data: Any, registry: dict[str, Any], into: str) -> Any:
    """Return the mapping ``data`` with the sections of the registered ``registry`` taken out
    into ``into`` (each validated by its model; a missing one at its defaults)."""
    if not isinstance(data, dict):
        return data
    out = dict(data)
    given = out.pop(into, None)
    settings: dict[str, Any] = dict(given) if isinstance(given, dict) else {}
    for name, reg in registry.items():
        model = getattr(reg, "config", None)
        if model is None:
            continue
        raw = out.pop(reg.section, settings.get(name, {}))
        if isinstance(raw, model):
            settings[name] = raw
            continue
        if not isinstance(raw, dict):
            raise ParameterError(reg.section, raw, "must be a table")
        try:
            settings[name] = model(**raw)
        except ParameterError as exc:
            raise ParameterError(f"{reg.section}.{exc.field}", exc.value, exc.rule) from None
    out[into] = settings
    return out


def flatten_sections(dumped: dict[str, Any], registry: dict[str, Any]) -> dict[str, Any]:
    """Return a model's dump with its registered sections back at its top level."""
    settings = dumped.pop("settings", {}) or {}
    for name, value in settings.items():
        reg = registry.get(name)
        dumped[reg.section if reg is not None else name] = value
    return dumped


#: The estimator's settings in the loop where they differ from :class:`EstimatorConfig`'s (which
#: suit a scan of a part at 20 mm/s, ``polishbot sense``): there the tool moves faster and the
#: query with it, so a shorter window, refits twice as often, two Gauss-Newton iterations and no
#: cubic term do better (docs/sensing.md, "In the closed loop", measured over seeds of the default
#: job). Keys given in ``[sensing.estimator]`` override these.
LOOP_ESTIMATOR: dict[str, Any] = {
    "window_time": 1.5,
    "max_points": 400,
    "refit_every": 12,
    "iterations": 2,
    "cubic": False,
}


class SensingConfig(FrozenModel):
    """The rangefinder array in the loop (SI): its sensors, geometry and estimator, how often
    the estimator is asked, and the tracks of the sensed wall's difference from the drawing
    (:mod:`polishbot.sim.loop.blocks.tracker`): an estimate is followed if it agrees with the track
    within ``track_gate`` of its σ, wherever the drawing says the wall should be."""

    enabled: bool = True
    estimate_every: int = Field(10, ge=1, le=1000, description="control samples between queries")
    correct_distance: bool = True
    look_ahead_s: float = Field(0.0, ge=0, le=5.0, allow_inf_nan=False)
    track_gate: float = Field(4.0, ge=1.0, le=100.0, allow_inf_nan=False)
    track_reset_after: int = Field(6, ge=2, le=1000)
    correction_rate_max_m_s: float = Field(0.05, gt=0, le=1.0, allow_inf_nan=False)
    distance_sigma_floor_m: float = Field(3e-4, gt=0, le=0.05, allow_inf_nan=False)
    distance_slope_noise: float = Field(5.0, ge=0, le=1e4, allow_inf_nan=False)
    angle_sigma_floor_rad: float = Field(0.0087, gt=0, le=0.5, allow_inf_nan=False)
    angle_slope_noise: float = Field(100.0, ge=0, le=1e6, allow_inf_nan=False)
    angle_time_constant_s: float = Field(0.05, gt=0, le=10.0, allow_inf_nan=False)
    angle_rate_max_rad_s: float = Field(3.0, gt=0, le=100.0, allow_inf_nan=False)
    blackouts_s: tuple[tuple[Seconds, Seconds], ...] = ()
    seed_offset: int = Field(1, ge=0, lt=2**63, description="added to the scenario's seed for the sensors")
    sensor: SensorSpec = Field(default_factory=SensorSpec)
    geometry: ArrayGeometry = Field(default_factory=ArrayGeometry)
    estimator: EstimatorConfig = Field(default_factory=lambda: EstimatorConfig(**LOOP_ESTIMATOR))

    @field_validator("estimator", mode="before")
    @classmethod
    def _loop_estimator(cls, value: Any) -> Any:
        """Fill the keys a ``[sensing.estimator]`` table leaves out from the loop's settings."""
        return {**LOOP_ESTIMATOR, **value} if isinstance(value, dict) else value

    @model_validator(mode="after")
    def _blackouts(self) -> SensingConfig:
        for t0, t1 in self.blackouts_s:
            if not (t1 >= t0):
                raise ParameterError("blackouts_s", [t0, t1], "each [start, end] needs end >= start")
        return self


class SupervisorConfig(FrozenModel):
    """The safety monitor's limits (SI; :mod:`polishbot.sim.loop.limits`), and each plugin
    limit's keys (``[supervisor.<name>]``, :mod:`polishbot.plugins`)."""

    enabled: bool = True
    force_max_N: float | None = Field(None, gt=0, le=1e5, allow_inf_nan=False, description="default 2 × F_d")
    penetration_max_m: float = Field(0.003, gt=0, le=0.1, allow_inf_nan=False)
    tool_angle_max_rad: float = Field(0.35, gt=0, le=1.6, allow_inf_nan=False)
    contact_loss_max_s: float = Field(0.5, gt=0, le=100.0, allow_inf_nan=False)
    joint_margin: tuple[Margin, Margin, Margin] = (0.002, 0.005, 0.005)
    approach_timeout_s: float = Field(30.0, gt=0, le=1000.0, allow_inf_nan=False)
    chatter_observer: bool = True
    chatter_rms_N: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    chatter_band_hz: float = Field(30.0, gt=0, le=1e4, allow_inf_nan=False)
    chatter_backoff: float = Field(0.5, gt=0, le=1.0, allow_inf_nan=False)
    #: The plugin limits' keys, by name (their sections in the file).
    settings: dict[str, Any] = Field(default_factory=dict)

    def check(self, control_period: float) -> None:
        """Raise where the chatter observer's band is not below the control rate's Nyquist rate."""
        if self.chatter_observer:
            below_nyquist(
                "supervisor.chatter_band_hz", self.chatter_band_hz, 1.0 / control_period, "the control rate"
            )

    @model_validator(mode="before")
    @classmethod
    def _sections(cls, data: Any) -> Any:
        return registered_sections(data, plugins.limits(), "settings")

    @model_serializer(mode="wrap")
    def _flat(self, handler: Any) -> dict[str, Any]:
        return flatten_sections(handler(self), plugins.limits())

    @classmethod
    def sections(cls) -> dict[str, type[FrozenModel]]:
        """Return the plugin limits' sections (``[supervisor.<section>]``) and their models."""
        return {r.section: r.config for r in plugins.limits().values() if r.config is not None}


class ApproachConfig(FrozenModel):
    """How the tool comes to the wall and lands (SI; :class:`polishbot.sim.loop.ApproachParams`)."""

    standoff_m: float = Field(0.01, gt=0, le=0.2, allow_inf_nan=False)
    max_speed_m_s: float = Field(0.02, gt=0, le=0.5, allow_inf_nan=False)
    touch_speed_m_s: float = Field(0.002, gt=0, le=0.1, allow_inf_nan=False)
    gain_1_s: float = Field(2.0, gt=0, le=100.0, allow_inf_nan=False)
    accel_m_s2: float = Field(0.2, gt=0, le=10.0, allow_inf_nan=False)
    touch_force_N: float = Field(2.0, gt=0, le=1e4, allow_inf_nan=False)
    ramp_s: float = Field(0.25, ge=0, le=10.0, allow_inf_nan=False)
    max_landing_s: float = Field(1.5, gt=0, le=60.0, allow_inf_nan=False)
    overrun_m: float = Field(0.015, gt=0, le=0.2, allow_inf_nan=False)


class RetractConfig(FrozenModel):
    """How the tool leaves the wall at the end or on an abort (SI): along its normal on an S-curve,
    then a hold; on an abort the feed meanwhile comes to rest along the plan at
    ``stop_accel_m_s2``, a controlled stop, faster than the planner's ``amax_m_s2`` (which is the
    path's smoothness, not what the arm can do)."""

    distance_m: float = Field(0.02, gt=0, le=0.5, allow_inf_nan=False)
    speed_m_s: float = Field(0.05, gt=0, le=1.0, allow_inf_nan=False)
    accel_m_s2: float = Field(1.0, gt=0, le=10.0, allow_inf_nan=False)
    jerk_m_s3: float = Field(100.0, gt=0, le=1e4, allow_inf_nan=False)
    hold_s: float = Field(0.05, ge=0, le=10.0, allow_inf_nan=False)
    stop_accel_m_s2: float = Field(5.0, gt=0, le=100.0, allow_inf_nan=False)


class SimulationConfig(FrozenModel):
    """The simulator's clocks (SI): the control period, the plant's RK4 steps within it (``"auto"``:
    from the plant's stiffest eigenvalues, :mod:`polishbot.sim.plant.stepping`), and how long the tool
    stays at the path's end after the motion (to see the vibration settle)."""

    control_period_s: float = Field(1e-3, gt=0, le=0.01, allow_inf_nan=False)
    substeps: int | Literal["auto"] = Field("auto")

    @field_validator("substeps")
    @classmethod
    def _substeps(cls, value: int | str) -> int | str:
        if isinstance(value, bool) or (isinstance(value, int) and not 1 <= value <= 64):
            raise ValueError("must be 'auto' or an integer in [1, 64]")
        return value

    settle_s: float = Field(0.3, ge=0, le=10.0, allow_inf_nan=False)
    #: The kernels of the loop, the plant and the estimator: "compiled" (numba) or "interpreted",
    #: the same functions run by Python (tens of times slower; the same numbers, bit for bit).
    kernels: Literal["compiled", "interpreted"] = "compiled"

    @property
    def compiled(self) -> bool:
        """Return whether the kernels run compiled."""
        return self.kernels == "compiled"


class CoverageConfig(FrozenModel):
    """Full coverage (SI, radians; the target's depth in µm, as a user states it).

    ``strategy = "meridians"``: ``passes`` meridian passes with the deputy body indexing the
    shell between them (``passes = 1``: the single pass of the default job).
    ``strategy = "spiral"``: the deputy body turns the shell while the arm feeds along the
    meridian (:mod:`polishbot.sim.coverage.spiral`), at the surface speed ``surface_speed_m_s``
    (capped by the deputy body's rate), the helix advancing by ``pitch_m`` per turn, or by the
    pitch that removes the ``target``'s depth.

    ``target``: what the job should remove, ``"uniform"`` (``target_depth_um`` everywhere) or
    the path of a CSV map (columns ``s_mm,phi_deg,depth_um`` on any grid, traces or scattered, or
    a point cloud ``x_mm,y_mm,z_mm,depth_um``; read by :func:`polishbot.io.load_target_map`);
    None: no target, the removal is only measured.
    """

    strategy: Literal["meridians", "spiral"] = "meridians"
    passes: int = Field(1, ge=1, le=3600)
    footprint_width_m: float = Field(0.03, gt=0, le=1.0, allow_inf_nan=False)
    runout_m: float = Field(0.0, ge=0, le=0.05, allow_inf_nan=False)
    runout_phase_rad: float = Field(0.0, ge=-2 * math.pi, le=2 * math.pi, allow_inf_nan=False)
    return_speed_m_s: float = Field(0.2, gt=0, le=10.0, allow_inf_nan=False)
    surface_speed_m_s: float = Field(0.25, gt=0, le=10.0, allow_inf_nan=False)
    pitch_m: float | None = Field(None, gt=0, le=1.0, allow_inf_nan=False)
    target: str | None = Field(None, min_length=1)
    target_depth_um: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    #: How a map file becomes the planner's grid (polishbot.sim.coverage.metrology): "auto" (a
    #: complete grid bilinear, meridian traces by a periodic spline, other points by the RBF),
    #: or one of them; the RBF's smoothing (scipy's); a point cloud's farthest point kept [mm].
    target_interpolation: Literal["auto", "bilinear", "traces", "rbf"] = "auto"
    target_smoothing: float = Field(0.0, ge=0, le=1e6, allow_inf_nan=False)
    target_offset_max_mm: float = Field(5.0, gt=0, le=1000.0, allow_inf_nan=False)
    #: A target map's dwell plan varies the force set point within desired_force_N·(1 ± this).
    force_modulation: float = Field(0.5, ge=0, lt=1, allow_inf_nan=False)
    #: Meridian passes: "constant" force, or "scheduled" along the meridian ∝ ρ(s) within the
    #: modulation's range (a pass removes ∝ F/ρ: see polishbot.sim.coverage.passes).
    meridian_force: Literal["constant", "scheduled"] = "constant"

    @model_validator(mode="after")
    def _consistent(self) -> CoverageConfig:
        if self.target == "uniform" and self.target_depth_um is None:
            raise ParameterError("target_depth_um", None, 'is needed by target = "uniform"')
        if self.target is None and self.target_depth_um is not None:
            raise ParameterError("target_depth_um", self.target_depth_um, 'needs target = "uniform"')
        if self.target not in (None, "uniform") and self.target_depth_um is not None:
            raise ParameterError(
                "target_depth_um",
                self.target_depth_um,
                "is for a uniform target; a map file gives its own depths",
            )
        if self.strategy == "spiral":
            if self.pitch_m is None and self.target is None:
                raise ParameterError(
                    "pitch_m", None, "or a target is needed by the spiral (a target's depth sets the pitch)"
                )
            if self.pitch_m is not None and self.target is not None:
                raise ParameterError("pitch_m", self.pitch_m, "give the spiral pitch_m or a target, not both")
            if self.pitch_m is not None and self.pitch_m > self.footprint_width_m:
                raise ParameterError(
                    "pitch_m",
                    self.pitch_m,
                    "leaves bare bands between the turns"
                    f" (at most footprint_width_m, {self.footprint_width_m:g} m)",
                )
        elif self.pitch_m is not None:
            raise ParameterError("pitch_m", self.pitch_m, 'is the spiral\'s (strategy = "spiral")')
        return self

    @property
    def is_full(self) -> bool:
        """Return whether the job covers the surface (a spiral, or more than one meridian)."""
        return self.strategy == "spiral" or self.passes > 1

    def single_pass(self) -> CoverageConfig:
        """Return the coverage of the single meridian pass (the default job's)."""
        return self.replace(strategy="meridians", passes=1, pitch_m=None)

    @property
    def target_is_file(self) -> bool:
        """Return whether ``target`` names a map file."""
        return self.target not in (None, "uniform")


class Scenario(FrozenModel):
    """A job: the robot, the shell, its deviations, the planning and the control."""

    seed: int = Field(0, ge=0, lt=2**63, description="any integer in [0, 2^63)")
    cell: CellConfig = Field(default_factory=CellConfig)
    robot: RobotParams = Field(default_factory=RobotParams)
    model_error: ModelError = Field(default_factory=ModelError)
    actuators: ActuatorsConfig = Field(default_factory=ActuatorsConfig)
    workpiece: WorkpieceConfig = Field(default_factory=WorkpieceConfig)
    shell: ShellConfig = Field(default_factory=ShellConfig)
    deviations: Deviations = Field(default_factory=Deviations)
    planning: PlanningConfig = Field(default_factory=PlanningConfig)
    control: ControlConfig = Field(default_factory=ControlConfig)
    force_sensor: ForceSensorConfig = Field(default_factory=ForceSensorConfig)
    sensing: SensingConfig = Field(default_factory=SensingConfig)
    scan: ScanConfig = Field(default_factory=ScanConfig)
    supervisor: SupervisorConfig = Field(default_factory=SupervisorConfig)
    approach: ApproachConfig = Field(default_factory=ApproachConfig)
    retract: RetractConfig = Field(default_factory=RetractConfig)
    tool: ToolConfig = Field(default_factory=ToolConfig)
    contact: ContactParams = Field(default_factory=ContactParams)
    wall_mode: WallModeParams = Field(default_factory=WallModeParams)
    simulation: SimulationConfig = Field(default_factory=SimulationConfig)
    coverage: CoverageConfig = Field(default_factory=CoverageConfig)
    deputy: DeputyParams = Field(default_factory=DeputyParams)

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data: Any) -> Any:
        return under_preset(data)

    @model_validator(mode="after")
    def _rates(self) -> Scenario:
        # The joint loops are discrete at the control period: beyond a tenth of its rate they ring.
        top = 0.1 / self.simulation.control_period_s
        if self.control.joint_bandwidth_Hz > top:
            raise ParameterError(
                "control.joint_bandwidth_Hz",
                self.control.joint_bandwidth_Hz,
                f"must be at most a tenth of the control rate ({top:g} Hz at"
                f" simulation.control_period_s = {self.simulation.control_period_s:g} s)",
            )
        # The pad's compression at the set point: past the supervisor's limit the job would stop at
        # the touch (and the tool's target would lie that far behind the wall).
        laws = plugins.contact_laws()
        if self.contact.law not in laws:
            raise ParameterError("contact.law", self.contact.law, f"must be one of {', '.join(laws)}")
        law = laws[self.contact.law]
        squeeze = float(law.depth(law.build(self.contact), self.control.desired_force_N))
        if squeeze > self.supervisor.penetration_max_m:
            raise ParameterError(
                "control.desired_force_N",
                self.control.desired_force_N,
                f"compresses the pad by {squeeze * 1e3:.3g} mm (the contact law's depth at F_d),"
                f" beyond supervisor.penetration_max_m = {self.supervisor.penetration_max_m * 1e3:g} mm",
            )
        return self

    @classmethod
    def from_toml_text(cls, text: str, source: str = "<scenario>") -> Scenario:
        """Return the scenario in ``text``; errors name the source, the key and the rule."""
        try:
            doc: dict[str, Any] = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(source, "TOML", f"invalid TOML: {exc}") from None
        try:
            return cls.from_mapping(doc)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc.field}", exc.value, exc.rule) from None


#: The embedded scenarios by name, and their files in this package.
EMBEDDED = {"default": "default_scenario.toml", "full-coverage": "full_coverage.toml"}


def embedded_scenario_text(name: str = "default", cell: str | None = None) -> str:
    """Return the embedded scenario ``name`` (TOML): "default" or "full-coverage"; on the cell
    preset ``cell`` (:data:`polishbot.sim.job.cell.PRESETS`) instead of its own, if given."""
    if name not in EMBEDDED:
        raise ParameterError("scenario", name, f"must be one of {', '.join(EMBEDDED)}")
    text = files("polishbot.sim.job").joinpath(EMBEDDED[name]).read_text(encoding="utf-8")
    return text if cell is None else on_cell(text, cell)


def on_cell(text: str, cell: str) -> str:
    """Return the scenario TOML ``text`` with its ``[cell] preset`` set to ``cell``."""
    if cell not in PRESETS:
        raise ParameterError("cell.preset", cell, f"must be one of {', '.join(PRESETS)}")
    line = re.compile(r'^preset = "[^"]*"', re.MULTILINE)
    if re.search(r"^\[cell\]", text, re.MULTILINE) and line.search(text):
        return line.sub(f'preset = "{cell}"', text, count=1)
    return f'{text.rstrip()}\n\n[cell]\npreset = "{cell}"\n'


def default_scenario_text(cell: str | None = None) -> str:
    """Return the embedded default scenario (TOML): the paper's job, on the lab cell (or on
    ``cell``)."""
    return embedded_scenario_text("default", cell)
