"""PID, HSIC and ExtendedHSIC: formulas, options, runtime faults."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polishbot.control import HSIC, PID, ExtendedHSIC, run_loop
from polishbot.control.example import paper_plant, reference_signal
from polishbot.errors import ParameterError

E_TH = (15.0, 10.0, 5.0, 1.0)
DE_TH = (10.0, 5.0, 1.0, 0.5)


def test_pid_positional_form_and_clamp() -> None:
    c = PID(2.0, 3.0, 0.5, 0.01, 100.0)
    assert c.update(1.0) == pytest.approx(2.0 * 1 + 3.0 * 0.01 + 0.5 * 1.0 / 0.01)
    assert c.update(1.5) == pytest.approx(2.0 * 1.5 + 3.0 * 0.025 + 0.5 * 0.5 / 0.01)
    sat = PID(10.0, 0.0, 0.0, 0.01, 1.0)
    assert sat.update(5.0) == 1.0 and sat.update(-5.0) == -1.0


def test_pid_anti_windup_and_filter() -> None:
    wind = PID(1.0, 100.0, 0.0, 0.01, 1.0)
    aw = PID(1.0, 100.0, 0.0, 0.01, 1.0, anti_windup=True)
    for _ in range(100):
        wind.update(5.0)
        aw.update(5.0)
    assert aw.integral < wind.integral
    assert aw.integral == pytest.approx(0.0)
    filt = PID(0.0, 0.0, 1.0, 0.01, 1e9, derivative_filter=0.1)
    raw = PID(0.0, 0.0, 1.0, 0.01, 1e9)
    assert abs(filt.update(1.0)) < abs(raw.update(1.0))
    with pytest.raises(ParameterError, match="derivative_filter"):
        PID(1, 0, 0, 0.01, 1, derivative_filter=-1.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_error_holds_output_and_flags(bad: float) -> None:
    for c in (
        PID(0.5, 0.001, 0.001, 0.001, 10),
        HSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH),
        ExtendedHSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH, memory_gain=0.2, inhibit_samples=3),
    ):
        u1 = c.update(3.0)
        u2 = c.update(bad)
        assert u2 == u1 and math.isfinite(u2)
        assert c.faults == 1 and c.mode == "fault-hold"
        assert math.isfinite(c.update(2.0))


def test_hsic_modes_outputs() -> None:
    c = HSIC(0.5, 0.001, 0.001, 0.001, 10.0, E_TH, DE_TH)
    assert c.update(20.0) == 10.0 and c.mode == "bang-bang" and c.psi == 2
    c.reset()
    u = c.update(3.0)  # e0 = 0 so Δe = 3 > 0: error growing → PID
    assert c.mode == "pid"
    assert u == pytest.approx(0.5 * 3 + 0.001 / 0.001 * 3 + 0.001 * 3 * 0.001)
    u = c.update(2.9)  # falling slowly, |e| in [e4, e3), |Δe| < ė3 → P
    assert c.mode == "p" and u == pytest.approx(0.5 * 2.9)
    c.update(0.5)
    c.update(0.45)  # small and slow → hold
    assert c.mode == "hold"


def test_hsic_reading_options_change_behaviour() -> None:
    r = reference_signal("square", 10.0)
    plant = paper_plant()
    base = run_loop(HSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH), plant, r).mae
    for opt in (
        {"rate": "per_second"},
        {"derivative": "per_sample"},
        {"integrate": "in_pid_mode"},
        {"clamp": "none"},
        {"first_difference": "zero"},
        {"form": "incremental"},
    ):
        res = run_loop(HSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH, **opt), plant, r).mae  # type: ignore[arg-type]
        assert math.isfinite(res)
        if "rate" in opt or "derivative" in opt or "clamp" in opt or "form" in opt:
            assert res != pytest.approx(base, rel=1e-9), opt


def test_incremental_hsic_equals_pid_while_the_error_grows() -> None:
    """Always in ψ1 (|e| growing, below e1), the incremental form is the positional PID."""
    e = 0.1 * np.arange(1, 200) ** 1.5 * 1e-2  # |e| grows every sample, stays below e1 = 15
    inc = HSIC(0.5, 2.0, 0.01, 0.001, 1e9, E_TH, DE_TH, form="incremental")
    pid = PID(0.5, 2.0, 0.01, 0.001, 1e9)
    for ek in e:
        u_inc, u_pid = inc.update(float(ek)), pid.update(float(ek))
        assert inc.mode == "pid"
        assert u_inc == pytest.approx(u_pid, rel=1e-12, abs=1e-12)


def test_incremental_hsic_keeps_the_integral_in_p_mode() -> None:
    """In ψ4 the positional form drops to K_p·e; the incremental one keeps what the integral
    built up and adds K_p·Δe."""
    pos = HSIC(0.5, 50.0, 0.0, 0.001, 10.0, E_TH, DE_TH)
    inc = HSIC(0.5, 50.0, 0.0, 0.001, 10.0, E_TH, DE_TH, form="incremental")
    for c in (pos, inc):
        for ek in np.linspace(0.5, 3.0, 50):  # growing: ψ1 builds the integral
            c.update(float(ek))
    held = inc.u
    u_pos, u_inc = pos.update(2.95), inc.update(2.95)  # falling slowly: ψ4
    assert pos.mode == inc.mode == "p"
    assert u_pos == pytest.approx(0.5 * 2.95)
    assert u_inc == pytest.approx(held + 0.5 * (2.95 - 3.0))


def test_extended_with_defaults_equals_hsic() -> None:
    r = reference_signal("sine", 12.0)
    plant = paper_plant()
    a = run_loop(HSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH), plant, r)
    b = run_loop(ExtendedHSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH), plant, r)
    np.testing.assert_array_equal(a.u, b.u)
    assert a.mode == b.mode


def test_extended_remembers_peaks_and_inhibits() -> None:
    c = ExtendedHSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH, memory_gain=0.5, inhibit_samples=4)
    for e in (1.0, 2.0, 3.0, 2.5, 2.0, 1.5, 1.0):
        c.update(e)
    assert c.peaks == 1  # one peak, of 3.0
    assert c.memory == pytest.approx(3.0)
    res = run_loop(c, paper_plant(), reference_signal("square", 10.0))
    assert "inhibit" in res.mode
    with pytest.raises(ParameterError, match="gains"):
        ExtendedHSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH, gains={"bang": (1, 0, 0)})
    with pytest.raises(ParameterError, match="memory_decay"):
        ExtendedHSIC(0.5, 0.001, 0.001, 0.001, 10, E_TH, DE_TH, memory_decay=2.0)
