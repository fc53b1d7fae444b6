"""The bad-input corpus: inputs a new user gives (typos, spreadsheet exports, unit mix-ups, huge
and tiny values, files that are not what they claim), one case per (command, file type, class).

Each case is ``name: (argv, files)``: the command line, run in a fresh folder holding ``files``
(name → text or bytes). Every case must be refused with exit 2, one line naming the file, key or
option, before any work and with nothing written (tests/cli/test_bad_input_everywhere.py;
benchmarks/bench_refusals.py times them).
"""

from __future__ import annotations

import math

Files = dict[str, str | bytes]
CASES: dict[str, tuple[list[str], Files]] = {}


def _add(name: str, argv: list[str], files: Files | None = None) -> None:
    assert name not in CASES, name
    CASES[name] = (argv, dict(files or {}))


def _simulate(toml: str, *extra: str) -> tuple[list[str], Files]:
    return ["simulate", "--config", "job.toml", "--out", "run", *extra], {"job.toml": toml}


# -- scenario TOML: every section, the classes NaN/inf, bool and string for a number, out of the
# physical range at both ends, wrong length, cross-field rules, typos and broken TOML.
_FEATURE = "[[deviations.features]]\nkind = '{kind}'\nat_m = {at}\nheight_m = {h}\nwidth_m = 0.005\n"
SCENARIO = {
    "contact.stiffness bool": "[contact]\nstiffness = true\n",
    "contact.stiffness string": "[contact]\nstiffness = '5e4'\n",
    "contact.stiffness negative": "[contact]\nstiffness = -5.0\n",
    "contact.friction huge": "[contact]\nfriction = 5.0\n",
    "contact.slip_velocity zero": "[contact]\nslip_velocity = 0.0\n",
    "sensing.geometry.a nan": "[sensing.geometry]\na = nan\n",
    "sensing.geometry.l0 huge": "[sensing.geometry]\nl0 = 1e308\n",
    "sensing.geometry.b huge": "[sensing.geometry]\nb = 40.0\n",
    "sensing.geometry.x1 inf": "[sensing.geometry]\nx1 = inf\n",
    "sensing.geometry.psi huge": "[sensing.geometry]\npsi = 100.0\n",
    "sensing.sensor.noise_std negative": "[sensing.sensor]\nnoise_std = -0.001\n",
    "sensing.sensor.dropout above 1": "[sensing.sensor]\ndropout = 1.5\n",
    "sensing.sensor.rate_hz zero": "[sensing.sensor]\nrate_hz = 0.0\n",
    "sensing.sensor.rate_hz huge": "[sensing.sensor]\nrate_hz = 1e9\n",
    "sensing.sensor.min_range above max": "[sensing.sensor]\nmin_range = 0.9\nmax_range = 0.1\n",
    "sensing.sensor.min_range huge": "[sensing.sensor]\nmin_range = 1e12\nmax_range = 1e13\n",
    "sensing.sensor.quantization huge": "[sensing.sensor]\nquantization = 1.0\n",
    "sensing.sensor.spike_max inf": "[sensing.sensor]\nspike_max = inf\n",
    "sensing.estimator.bandwidth huge": "[sensing.estimator]\nbandwidth = 1e308\n",
    "sensing.estimator.gate nan": "[sensing.estimator]\ngate = nan\n",
    "sensing.estimator.iterations fraction": "[sensing.estimator]\niterations = 2.5\n",
    "sensing.estimator.windw_time typo": "[sensing.estimator]\nwindw_time = 1.0\n",
    "sensing.estimator.min_points above max": "[sensing.estimator]\nmin_points = 500\nmax_points = 100\n",
    "sensing.estimator.max_points huge": "[sensing.estimator]\nmax_points = 100000000\n",
    "sensing.estimator.stale_after huge": "[sensing.estimator]\nstale_after = 1e9\n",
    "sensing.estimate_every huge": "[sensing]\nestimate_every = 100000000\n",
    "sensing.look_ahead_s negative": "[sensing]\nlook_ahead_s = -1.0\n",
    "sensing.blackouts_s reversed": "[sensing]\nblackouts_s = [[2.0, 1.0]]\n",
    "sensing.blackouts_s huge": "[sensing]\nblackouts_s = [[1.0, 1e300]]\n",
    "sensing.blackouts_s flat": "[sensing]\nblackouts_s = [1.0, 2.0]\n",
    "seed negative": "seed = -3\n",
    "seed 2^63": "seed = 9223372036854775808\n",
    "seed fraction": "seed = 1.5\n",
    "seed bool": "seed = true\n",
    "deviations.seed negative": "[deviations]\nseed = -1\n",
    "deviations.waviness_amplitude huge": "[deviations]\nwaviness_amplitude = 1.0\n",
    "deviations.bumps huge": "[deviations]\nbumps = 100000000\n",
    "deviations.offset_y far": "[deviations]\noffset_y = 5.0\n",
    "deviations.step_height huge": "[deviations]\nstep_height = -3.0\n",
    "planning.feed huge": "[planning]\nfeed_curved_m_s = 1e308\n",
    "planning.feed zero": "[planning]\nfeed_curved_m_s = 0.0\n",
    "planning.feed tiny": "[planning]\nfeed_curved_m_s = 1e-9\nfeed_straight_m_s = 1e-9\n",
    "planning.amax tiny": "[planning]\namax_m_s2 = 1e-12\n",
    "planning.feeds_m_s bool": "[planning]\nfeeds_m_s = [0.05, true, 0.05]\n",
    "planning.feeds_m_s length": "[planning]\nfeeds_m_s = [0.05, 0.05]\n",
    "planning.feeds_m_s nan": "[planning]\nfeeds_m_s = [0.05, nan, 0.05]\n",
    "planning.planner unknown": "[planning]\nplanner = 'bang'\n",
    "robot.l2 huge": "[robot]\nl2 = 1e308\n",
    "robot.m1 huge": "[robot]\nm1 = 1e9\n",
    "robot.m1 negative": "[robot]\nm1 = -1.0\n",
    "robot.d1_range huge": "[robot]\nd1_range = [0.0, 1e6]\n",
    "robot.l2 short of the wall": "[robot]\nl2 = 0.2\n",
    "wall_mode.frequency huge": "[wall_mode]\nfrequency = 1e6\n",
    "wall_mode.damping_ratio negative": "[wall_mode]\ndamping_ratio = -0.1\n",
    "control.desired_force_N huge": "[control]\ndesired_force_N = 1e6\n",
    "control.controller unknown": "[control]\ncontroller = 'lqr'\n",
    "control.pid.kp negative": "[control.pid]\nkp = -1.0\n",
    "control.hsic.ki huge": "[control.hsic]\nki = 1e300\n",
    "control.hsic.e_thresholds_N rising": "[control.hsic]\ne_thresholds_N = [0.1, 1.0, 2.0, 8.0]\n",
    "control.hsic.e_thresholds_N short": "[control.hsic]\ne_thresholds_N = [1.0]\n",
    "control.extended_hsic.de_thresholds_N zero": (
        "[control.extended_hsic]\nde_thresholds_N = [5.0, 2.0, 0.5, 0.0]\n"
    ),
    "control.desired_force_N past the pad": "[control]\ndesired_force_N = 1000.0\n",
    "contact.stiffness too soft for the force": "[contact]\nstiffness = 1000.0\n",
    "control.force_gain_m authority": "[control]\nforce_gain_m = 10.0\n",
    "control.u_max authority": "[control]\nu_max = 1e5\n",
    "control.joint_bandwidth_Hz above the rate": "[control]\njoint_bandwidth_Hz = 1e5\n",
    "control.joint_bandwidth_Hz above a tenth": "[control]\njoint_bandwidth_Hz = 150\n",
    "tool.spindle_rpm nan": "[tool]\nspindle_rpm = nan\n",
    "tool.preston_m2_N negative": "[tool]\npreston_m2_N = -1e-10\n",
    "simulation.substeps zero": "[simulation]\nsubsteps = 0\n",
    "simulation.substeps word": "[simulation]\nsubsteps = 'fast'\n",
    "simulation.control_period_s tiny": "[simulation]\ncontrol_period_s = 1e-9\n",
    "simulation.plant unknown": "[simulation]\nplant = 'gpu'\n",
    "supervisor.force_max_N negative": "[supervisor]\nforce_max_N = -1.0\n",
    "supervisor.joint_margin short": "[supervisor]\njoint_margin = [0.002]\n",
    "supervisor.joint_margin huge": "[supervisor]\njoint_margin = [10.0, 0.0, 0.0]\n",
    "workpiece.envelope_x_m reversed": "[workpiece]\nenvelope_x_m = [2.0, 1.0]\n",
    "workpiece.drawing missing": "[workpiece]\ndrawing = 'nothere.csv'\n",
    "shell.radius_m huge": "[shell]\nradius_m = 100.0\n",
    "shell.radius_m out of reach": "[shell]\nradius_m = 0.5\n",
    "shell.x0_m nan": "[shell]\nx0_m = nan\n",
    "shell.x0_m beyond the stroke": "[shell]\nx0_m = 5.0\n",
    "scan.sweep_deg huge": "[scan]\nsweep_deg = [0.0, 1e9]\n",
    "approach.standoff_m inf": "[approach]\nstandoff_m = inf\n",
    "retract.jerk_m_s3 zero": "[retract]\njerk_m_s3 = 0.0\n",
    "coverage.strategy unknown": "[coverage]\nstrategy = 'zigzag'\n",
    "coverage.pitch_m without the spiral": "[coverage]\npitch_m = 0.01\n",
    "coverage.target_depth_um a spiral longer than the log": (
        "[coverage]\nstrategy = 'spiral'\ntarget = 'uniform'\ntarget_depth_um = 100.0\n"
    ),
    "coverage.pitch_m a spiral longer than the log": "[coverage]\nstrategy = 'spiral'\npitch_m = 1e-5\n",
    "coverage.pitch_m wider than the Hertz track": (
        "[contact]\nlaw = 'hertz'\n[coverage]\nstrategy = 'spiral'\npitch_m = 0.01\n"
    ),
    "coverage.target missing": "[coverage]\nstrategy = 'spiral'\ntarget = 'nothere.csv'\n",
    "coverage.runout_phase_rad huge": "[coverage]\nrunout_phase_rad = 1e9\n",
    "coverage.target_interpolation unknown": "[coverage]\ntarget_interpolation = 'kriging'\n",
    "deviations.features kind unknown": _FEATURE.format(kind="crack", at=0.8, h=0.001),
    "deviations.features height negative": _FEATURE.format(kind="bead", at=0.8, h=-0.001),
    "deviations.features beyond the wall": _FEATURE.format(kind="dent", at=9.0, h=0.001),
    "deviations.features not a table": "[deviations]\nfeatures = [1, 2]\n",
    "retract.stop_accel_m_s2 zero": "[retract]\nstop_accel_m_s2 = 0\n",
    "coverage.target_smoothing negative": "[coverage]\ntarget_smoothing = -1.0\n",
    "cell.preset unknown": '[cell]\npreset = "lob"\n',
    "coverage.target_offset_max_mm zero": "[coverage]\ntarget_offset_max_mm = 0.0\n",
    "deputy.bandwidth_Hz huge": "[deputy]\nbandwidth_Hz = 1e9\n",
    "force_sensor.noise_std_N negative": "[force_sensor]\nenabled = true\nnoise_std_N = -0.1\n",
    "force_sensor.rate_Hz negative": "[force_sensor]\nenabled = true\nrate_Hz = -100.0\n",
    "force_sensor.rate_Hz zero": "[force_sensor]\nrate_Hz = 0.0\n",
    "force_sensor.tool_mass_kg negative": "[force_sensor]\ntool_mass_kg = -0.5\n",
    "force_sensor.filter_Hz above Nyquist": "[force_sensor]\nrate_Hz = 1000.0\nfilter_Hz = 600.0\n",
    "force_sensor.control_filter_Hz above the control's Nyquist": (
        "[force_sensor]\nenabled = true\nrate_Hz = 7000.0\ncontrol_filter_Hz = 900.0\n"
    ),
    "force_sensor.latency_s longer than the job": "[force_sensor]\nenabled = true\nlatency_s = 100.0\n",
    "force_sensor.tool_mass_error -100 %": "[force_sensor]\ntool_mass_error = -1.0\n",
    "force_sensor.bias_N nan": "[force_sensor]\nbias_N = nan\n",
    "force_sensor typo": "[force_sensor]\nnoise_N = 0.1\n",
    "model_error.m2 -100 %": "[model_error]\nm2 = -1.0\n",
    "model_error.l3 beyond -100 %": "[model_error]\nl3 = -2.5\n",
    "model_error.payload_kg negative": "[model_error]\npayload_kg = -1.0\n",
    "actuators.encoder_resolution negative": "[actuators]\nencoder_resolution = [0.0, -1e-5, 0.0]\n",
    "actuators.encoder_resolution short": "[actuators]\nencoder_resolution = [1e-6, 1e-5]\n",
    "actuators.velocity_filter_Hz above Nyquist": "[actuators]\nvelocity_filter_Hz = 800.0\n",
    "actuators.static_friction below Coulomb": (
        "[actuators]\ncoulomb_friction = [10.0, 1.0, 0.5]\nstatic_friction = [12.0, 0.5, 0.5]\n"
    ),
    "actuators.torque_bandwidth_Hz negative": "[actuators]\ntorque_bandwidth_Hz = [-100.0, 0.0, 0.0]\n",
    "actuators.ripple without a period": "[actuators]\ntorque_ripple = [0.02, 0.0, 0.0]\n",
    "section typo": "[contro]\ndesired_force_N = 20.0\n",
    "top-level typo": "sead = 1\n",
    "TOML syntax": "[control\ndesired_force_N = 20\n",
    "TOML duplicate key": "seed = 1\nseed = 2\n",
    "table given as a value": "control = 5\n",
}
for _name, _toml in SCENARIO.items():
    _add(f"simulate scenario: {_name}", *_simulate(_toml))
_add("simulate scenario: not UTF-8", *_simulate(""))
CASES["simulate scenario: not UTF-8"][1]["job.toml"] = b"\xff\xfe\x00\x01garbage"
_add("simulate scenario: missing file", ["simulate", "--config", "nothere.toml", "--out", "run"])
_add("simulate scenario: a folder", ["simulate", "--config", ".", "--out", "run"])
_add("compare scenario: bad value", ["compare", "--config", "job.toml"], {"job.toml": "[robot]\nm1 = -1\n"})
_add(  # the drawing; a real wall out of reach is the world (tests/sim/test_wall_features.py)
    "compare scenario: out of reach",
    ["compare", "--config", "job.toml"],
    {"job.toml": "[shell]\nradius_m = 0.6\n"},
)
_add(
    "tune-force scenario: out of reach",
    ["tune-force", "--config", "job.toml", "--trials", "1"],
    {"job.toml": "[shell]\nradius_m = 0.6\n"},
)
_add(
    "tune-force scenario: bad value",
    ["tune-force", "--config", "job.toml", "--trials", "1"],
    {"job.toml": "[control]\ndesired_force_N = nan\n"},
)
_add(
    "export scenario: bad value",
    ["export", "urdf", "a.urdf", "--config", "job.toml"],
    {"job.toml": "[sensing.geometry]\na = inf\n"},
)

# -- profile CSV files, as the real wall, the drawing and the wall to scan.
_CROSSING = "x_mm,y_mm\n" + "".join(
    f"{500 + 1200 * t + 500 * math.sin(2 * math.pi * t):.3f},{280 * math.sin(math.pi * t):.3f}\n"
    for t in (i / 59 for i in range(60))
)
PROFILES: dict[str, str | bytes] = {
    "mm under an m header": "x_m,y_m\n500,0\n900,300\n1300,300\n1700,0\n",
    "crosses itself": _CROSSING,
    "folds back": "x_mm,y_mm\n500,0\n600,250\n1300,300\n1300,100\n900,300\n1600,250\n1700,0\n",
    "too few points": "x_mm,y_mm\n500,0\n900,300\n",
    "NaN": "x_mm,y_mm\n500,0\n900,nan\n1300,300\n1700,0\n",
    "1e308": "x_mm,y_mm\n500,0\n900,1e308\n1300,300\n1700,0\n",
    "empty": "",
    "header only": "x_mm,y_mm\n",
    "text cell": "x_mm,y_mm\n500,0\n900,abc\n1300,300\n1700,0\n",
    "no header": "500,0\n900,300\n1300,300\n1700,0\n",
    "ragged row": "x_mm,y_mm\n500,0\n900,300,5\n1300,300\n1700,0\n",
    "repeated points": "x_mm,y_mm\n500,0\n500,0\n500,0\n500,0\n",
    "micrometres long": "x_mm,y_mm\n500,0\n500.001,0.001\n500.002,0.001\n500.003,0\n",
    "semicolons": "x_mm;y_mm\n500;0\n900;300\n1300;300\n1700;0\n",
    "binary": b"\x89PNG\r\n\x1a\n\x00\x00",
    "negative sigma": "x_mm,y_mm,sigma_mm\n500,0,1\n900,300,-1\n1300,300,1\n1700,0,1\n",
}
_WALL_ONLY = {  # pole to pole: what a wall the arm polishes must be
    "not pole to pole": "x_mm,y_mm\n500,0\n900,300\n1300,300\n1700,40\n",
    "below the axis": "x_mm,y_mm\n500,0\n900,300\n1300,-300\n1700,0\n",
}
#: A drawing out of the arm's reach is refused; a real wall so is the world, found in the run.
_OUT_OF_REACH = "x_mm,y_mm\n500,0\n520,200\n700,600\n1300,600\n1480,200\n1500,0\n"
for _name, _text in PROFILES.items():
    _add(
        f"simulate --actual-surface: {_name}",
        ["simulate", "--actual-surface", "w.csv", "--out", "run"],
        {"w.csv": _text},
    )
    _add(
        f"simulate --drawing csv: {_name}",
        ["simulate", "--drawing", "w.csv", "--out", "run"],
        {"w.csv": _text},
    )
    _add(f"sense --surface: {_name}", ["sense", "--surface", "w.csv"], {"w.csv": _text})
for _name, _text in _WALL_ONLY.items():
    _add(
        f"simulate --actual-surface: {_name}",
        ["simulate", "--actual-surface", "w.csv", "--out", "run"],
        {"w.csv": _text},
    )
    _add(
        f"simulate --drawing csv: {_name}",
        ["simulate", "--drawing", "w.csv", "--out", "run"],
        {"w.csv": _text},
    )
_add(
    "simulate --drawing csv: out of reach",
    ["simulate", "--drawing", "w.csv", "--out", "run"],
    {"w.csv": _OUT_OF_REACH},
)

# -- DXF drawings and other drawing names.
_add("simulate --drawing: missing DXF", ["simulate", "--drawing", "nothere.dxf", "--out", "run"])
_add(
    "simulate --drawing: not a DXF",
    ["simulate", "--drawing", "d.dxf", "--out", "run"],
    {"d.dxf": "not a dxf\n"},
)
_add(
    "simulate --drawing: an empty DXF",
    ["simulate", "--drawing", "d.dxf", "--out", "run"],
    {"d.dxf": "0\nSECTION\n2\nENTITIES\n0\nENDSEC\n0\nEOF\n"},
)
_add("simulate --drawing: unknown kind", ["simulate", "--drawing", "d.step", "--out", "run"], {"d.step": "x"})
_add("simulate --drawing: a word", ["simulate", "--drawing", "sphere", "--out", "run"])

# -- target maps.
_SPIRAL_TARGET = "[coverage]\nstrategy = 'spiral'\ntarget = 't.csv'\n"
TARGETS = {
    "NaN": "s_mm,phi_deg,depth_um\n0,0,nan\n",
    "negative depth": "s_mm,phi_deg,depth_um\n0,0,-1\n100,0,1\n",
    "huge depth": "s_mm,phi_deg,depth_um\n0,0,1e308\n",
    "wrong header": "a,b,c\n0,0,1\n",
    "empty": "",
    "phi of 360": "s_mm,phi_deg,depth_um\n0,360,1\n",
    "beyond the meridian": "s_mm,phi_deg,depth_um\n0,0,1\n1e6,0,1\n",
    "incomplete grid": "s_mm,phi_deg,depth_um\n0,0,0.2\n100,0,0.2\n0,180,0.2\n",
    "one ring": "s_mm,phi_deg,depth_um\n100,0,0.2\n100,90,0.2\n100,180,0.2\n100,270,0.2\n",
    "an empty trace file": "s_mm,phi_deg,depth_um\n",
    # The drawing's cylinder, 313 mm off the axis, written in metres.
    "a cloud in metres": "x_mm,y_mm,z_mm,depth_um\n"
    + "".join(f"{0.6 + 0.05 * k},0.313,0,0.2\n" for k in range(8)),
    "a cloud off the surface": "x_mm,y_mm,z_mm,depth_um\n"
    + "".join(f"{600 + 50 * k},900,0,0.2\n" for k in range(8)),
    "a cloud with a negative depth": "x_mm,y_mm,z_mm,depth_um\n800,313,0,-0.2\n",
}
for _name, _text in TARGETS.items():
    _argv, _files = _simulate(_SPIRAL_TARGET)
    _add(f"simulate target map: {_name}", _argv, {**_files, "t.csv": _text})

# -- robot parameter files.
ROBOT = {
    "l2 huge": "[robot]\nl2 = 1e308\n",
    "l2 a string": "[robot]\nl2 = 'long'\n",
    "m2 NaN": "[robot]\nm2 = nan\n",
    "not TOML": "robot: {l2: 1}\n",
    "unknown key": "[robot]\nl9 = 0.5\n",
    "r huge": "[robot]\nr = 5.0\n",
    "a second table": "[robot]\nl2 = 0.3\n[control]\nkp = 1\n",
}
for _name, _text in ROBOT.items():
    _add(f"robot --params: {_name}", ["robot", "--params", "r.toml"], {"r.toml": _text})
    _add(f"export --params: {_name}", ["export", "urdf", "a.urdf", "--params", "r.toml"], {"r.toml": _text})
_add("robot --params: missing", ["robot", "--params", "nothere.toml"])

# -- options of each command.
SENSE = {
    "standoff huge": ["--standoff-mm", "1e308"],
    "standoff zero": ["--standoff-mm", "0"],
    "speed tiny": ["--speed-mm-s", "0.001"],
    "speed NaN": ["--speed-mm-s", "nan"],
    "speed huge": ["--speed-mm-s", "1e308"],
    "noise negative": ["--noise-mm", "-1"],
    "noise inf": ["--noise-mm", "inf"],
    "dropout 1": ["--dropout", "1.0"],
    "spike negative": ["--spike", "-0.1"],
    "beam 90": ["--beam-deg", "90"],
    "waviness huge": ["--waviness-mm", "1e6"],
    "waviness above a quarter wavelength": ["--waviness-mm", "10", "--wavelength-mm", "20"],
    "wavelength zero": ["--wavelength-mm", "0"],
    "lag huge": ["--lag-mm", "1e9"],
    "seed negative": ["--seed", "-5"],
    "seed a word": ["--seed", "x"],
    "unknown option": ["--speeed", "20"],
}
for _name, _args in SENSE.items():
    _add(f"sense option: {_name}", ["sense", *_args])
_add("sense option: plot under a file", ["sense", "--plot", "f/p.png"], {"f": "x"})
_add("sense option: plot is a folder", ["sense", "--plot", "."])
TUNE = {
    "seed negative": ["--seed", "-1"],
    "seed huge": ["--seed", "99999999999999999999"],
    "budget zero": ["--budget", "0"],
    "budget huge": ["--budget", "1000000000000"],
    "amplitude NaN": ["--amplitude", "nan"],
    "amplitude huge": ["--amplitude", "1e308"],
    "amplitude negative": ["--amplitude", "-10"],
    "reference unknown": ["--reference", "ramp"],
}
for _name, _args in TUNE.items():
    _add(f"tune option: {_name}", ["tune", *_args])
TUNE_FORCE = {
    "trials zero": ["--trials", "0"],
    "controller unknown": ["--controllers", "lqr"],
    "controllers empty": ["--controllers", ""],
    "seeds zero": ["--seeds", "0"],
    "seed negative": ["--seed", "-1"],
    "workers negative": ["--workers", "-1"],
}
for _name, _args in TUNE_FORCE.items():
    _add(f"tune-force option: {_name}", ["tune-force", *_args])
_add("tune-force option: out under a file", ["tune-force", "--out", "f/x.md", "--trials", "1"], {"f": "x"})
COMPARE = {
    "planner unknown": ["--planners", "foo"],
    "controller unknown": ["--controllers", "lqr"],
    "controllers empty": ["--controllers", ""],
    "seeds zero": ["--seeds", "0"],
    "seed key unknown": ["--seeds", "2", "--seed-keys", "noise"],
    "jobs negative": ["--jobs", "-1"],
    "planner twice": ["--planners", "scurve,scurve", "--controllers", "pid"],
}
for _name, _args in COMPARE.items():
    _add(f"compare option: {_name}", ["compare", *_args])
SIMULATE = {
    "seed negative": ["--seed", "-1"],
    "seed 2^63": ["--seed", "9223372036854775808"],
    "jobs negative": ["--jobs", "-1"],
    "planner unknown": ["--planner", "foo"],
    "controller unknown": ["--controller", "lqr"],
    "scenario unknown": ["--scenario", "nope"],
}
for _name, _args in SIMULATE.items():
    _add(f"simulate option: {_name}", ["simulate", *_args, "--out", "run"])
_add(
    "simulate option: --config and --scenario",
    ["simulate", "--config", "job.toml", "--scenario", "default", "--out", "run"],
    {"job.toml": "seed = 1\n"},
)
_add("simulate option: out under a file", ["simulate", "--out", "f/run"], {"f": "x"})
_add("simulate option: out is a file", ["simulate", "--out", "f"], {"f": "x"})
_add("simulate option: out exists", ["simulate", "--out", "d"], {"d/keep.txt": "x"})
_add("export option: under a file", ["export", "urdf", "f/a.urdf"], {"f": "x"})
_add("export option: exists", ["export", "urdf", "a.urdf"], {"a.urdf": "x"})
_add("export option: segments", ["export", "urdf", "a.urdf", "--segments", "3"])
_add("reproduce option: plots under a file", ["reproduce", "hsic", "--plots", "f/d"], {"f": "x"})
_add("reproduce option: unknown result", ["reproduce", "table3"])
_add("scenario option: unknown name", ["scenario", "show", "nope"])

# -- sweep files.
_SWEEP_HEAD = "scenario = 'default'\nseeds = 1\n"
SWEEPS = {
    "TOML syntax": "[axes\n",
    "unknown axis": _SWEEP_HEAD + "[axes]\n'control.nonsense' = [1, 2]\n",
    "bad value on an axis": _SWEEP_HEAD + "[axes]\n'control.desired_force_N' = [20.0, -5.0]\n",
    "empty axis": _SWEEP_HEAD + "[axes]\n'control.desired_force_N' = []\n",
    "seeds negative": "scenario = 'default'\nseeds = -1\n[axes]\n'control.desired_force_N' = [20.0]\n",
    "a string for a number": _SWEEP_HEAD + "[axes]\n'control.desired_force_N' = ['20']\n",
    "unknown top key": "seedz = 3\n",
    "no scenario": "[axes]\n'control.desired_force_N' = [20.0]\n",
    "scenario file missing": "scenario = 'nothere.toml'\n[axes]\n'control.desired_force_N' = [20.0]\n",
}
for _name, _text in SWEEPS.items():
    _add(f"sweep file: {_name}", ["sweep", "s.toml", "--out", "out"], {"s.toml": _text})
_add("sweep file: missing", ["sweep", "s.toml", "--out", "out"])
_add(
    "sweep option: out under a file",
    ["sweep", "s.toml", "--out", "f/out"],
    {"s.toml": _SWEEP_HEAD + "[axes]\n'control.desired_force_N' = [20.0]\n", "f": "x"},
)
