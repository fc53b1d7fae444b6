"""The chatter observer: its filter against SciPy's Butterworth design, and its verdicts on
forces made to oscillate, compiled and interpreted; then a thin shell that chatters at the
default gains behind a hard pad, backed off (and quiet), or stopped naming the frequency."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from scipy import signal

from polishbot.layout import spec
from polishbot.sim.job.job import run_job
from polishbot.sim.job.scenario import Scenario
from polishbot.sim.loop.blocks.supervisor import INPUTS, Supervisor, SupervisorLimits
from polishbot.sim.loop.chatter import STATE, highpass

DT = 1e-3
LIM = SupervisorLimits(
    force_max=1e3, penetration_max=1.0, tool_angle_max=1.5, contact_loss_s=10.0,
    joint_ranges=((-10.0, 10.0),) * 3, dt=DT, chatter_rms=2.0, chatter_band_hz=30.0, chatter_backoff=0.5,
)  # fmt: skip
POLISH = {
    "phase": "polish", "q": (0.75, 0.5, -1.0), "penetration": 0.0005, "tool_angle_error": 0.0,
    "cx": 1.0, "cy": 0.25, "s": 0.1, "touched": True, "phase_time": 0.0,
}  # fmt: skip


def test_the_high_pass_is_scipys_butterworth() -> None:
    for f_c in (10.0, 30.0, 120.0):
        b, a = highpass(f_c, DT)
        bs, as_ = signal.butter(2, f_c, btype="highpass", fs=1.0 / DT)
        np.testing.assert_allclose(b, bs, rtol=1e-12)
        np.testing.assert_allclose((1.0, *a), as_, rtol=1e-12, atol=1e-15)


def _listen(force: np.ndarray, compiled: bool) -> tuple[Supervisor, list[float], str | None, float | None]:
    """Feed the forces one per sample; return the supervisor, its gain factor per sample, what
    stopped the job (None: nothing) and when."""
    sup = Supervisor(LIM, compiled)
    row = sup.tables.names.index("chatter")
    gains = []
    for k, f in enumerate(force):
        r = sup.step(t=k * DT, fn=float(f), **POLISH)  # type: ignore[arg-type]
        gains.append(float(sup.x[INPUTS.gain_scale]))
        if r is not None:
            assert sup.tables.ls[row, STATE.hz] > 0
            return sup, gains, r.what, k * DT
    return sup, gains, None, None


@pytest.mark.parametrize("compiled", [False, True], ids=["interpreted", "compiled"])
def test_a_steady_oscillation_backs_off_then_stops_naming_its_frequency(compiled: bool) -> None:
    t = np.arange(0, 1.5, DT)
    force = 20.0 + 4.0 * np.sin(2 * math.pi * 157.0 * t)  # 2.83 N RMS above a 2 N bound
    sup, gains, what, when = _listen(force, compiled)
    assert what == "chatter"
    assert sup.reason is not None and "at 157 Hz" in sup.reason.message  # ±0.5 Hz
    assert "to 50 %" in sup.reason.message
    first = gains.index(0.5)
    # backed off once the RMS (its 50 ms average rising) was past the bound for 50 ms, then
    # stopped 0.3 s later
    assert 0.05 < first * DT < 0.2
    assert when == pytest.approx(first * DT + 0.3, abs=2 * DT)


@pytest.mark.parametrize("compiled", [False, True], ids=["interpreted", "compiled"])
def test_an_oscillation_that_dies_after_backing_off_runs_on_at_the_lower_gain(compiled: bool) -> None:
    t = np.arange(0, 1.5, DT)
    amp = np.where(t < 0.15, 4.0, 4.0 * np.exp(-(t - 0.15) / 0.02))
    _, gains, what, _ = _listen(20.0 + amp * np.sin(2 * math.pi * 150.0 * t), compiled)
    assert what is None
    assert gains[-1] == 0.5


@pytest.mark.parametrize("compiled", [False, True], ids=["interpreted", "compiled"])
def test_just_below_the_bound_and_slow_changes_are_not_chatter(compiled: bool) -> None:
    t = np.arange(0, 1.5, DT)
    rng = np.random.default_rng(7)
    # 1.9 N RMS at 200 Hz (below 2 N), a 5 N swing at 2 Hz (below the band), and noise
    force = 20.0 + 1.9 * math.sqrt(2) * np.sin(2 * math.pi * 200.0 * t) + 5.0 * np.sin(2 * math.pi * 2 * t)
    force += rng.normal(0.0, 0.1, t.size)
    _, gains, what, _ = _listen(force, compiled)
    assert what is None and gains[-1] == 1.0
    # and just above it does back off
    _, gains, _, _ = _listen(20.0 + 2.1 * math.sqrt(2) * np.sin(2 * math.pi * 200.0 * t), compiled)
    assert min(gains) == 0.5


def test_the_observer_state_is_declared() -> None:
    assert {"rms", "hz", "backed"} <= set(spec(STATE).names)


#: A thin aluminium shell (1.5 mm) behind a hard pad, the model's default (ideal) cell and gains.
THIN = """
[shell]
thickness_m = 0.0015
material = "aluminium"
[contact]
stiffness = {k}
"""


@pytest.mark.slow
def test_a_thin_shell_that_chatters_at_the_default_gains_is_backed_off_or_stopped() -> None:
    # 200 kN/m: the force loop rings (4.0 N RMS of force error without the observer,
    # `python tools/shell_cases.py`); backed off to
    # half the gain, it is quiet and the pass completes. 300 kN/m: still ringing at half the
    # gain, the job stops naming the frequency.
    calm = run_job(Scenario.model_validate(tomllib.loads(THIN.format(k=2e5))))
    assert calm.status == "completed"
    assert calm.log.gain_scale is not None and calm.log.gain_scale[-1] == 0.5
    assert calm.metrics["force_error_rms_N"] < 1.0
    quiet = THIN.format(k=2e5) + "[supervisor]\nchatter_observer = false\n"
    off = Scenario.model_validate(tomllib.loads(quiet))
    ringing = run_job(off)
    assert ringing.metrics["force_error_rms_N"] > 3.0
    stopped = run_job(Scenario.model_validate(tomllib.loads(THIN.format(k=3e5))))
    assert stopped.status == "aborted"
    reason = stopped.metrics["abort_reason"]
    assert reason["what"] == "chatter"
    hz = float(reason["message"].split(" at ")[1].split(" Hz")[0])
    assert 100.0 < hz < 250.0
