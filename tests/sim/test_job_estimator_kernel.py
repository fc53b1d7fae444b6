"""A closed-loop job on the compiled estimator and on its numpy reference: the same job over 8
seeds, metric for metric, to round-off (the refits agree to round-off, and the loop's decisions
on them did not flip)."""

from __future__ import annotations

import math

import pytest

from polishbot.sim.job import run_job
from polishbot.sim.job.scenario import Scenario


@pytest.mark.slow
def test_the_job_is_the_same_on_the_compiled_and_the_reference_estimator() -> None:
    sc = Scenario()
    sc = sc.model_copy(update={"planning": sc.planning.replace(feeds_m_s=[0.2, 0.3, 0.2])})
    spread = []
    for seed in range(8):
        runs = {}
        for estimator in ("compiled", "reference"):
            s = sc.model_copy(update={"seed": seed, "simulation": sc.simulation.replace(estimator=estimator)})
            runs[estimator] = run_job(s).metrics
        ours, ref = runs["compiled"], runs["reference"]
        assert ours.keys() == ref.keys()
        for key, value in ref.items():
            if isinstance(value, float):
                assert math.isclose(ours[key], value, rel_tol=1e-9, abs_tol=1e-12), key
            elif key != "faults":
                assert ours[key] == value, key
        assert ours["faults"] == ref["faults"]
        spread.append(ref["gamma_estimation_rms_deg"])
    assert max(spread) > min(spread)  # the seeds do move the estimates
