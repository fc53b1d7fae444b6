"""A supervisor limit on how fast the contact force rises: it trips when F_n has risen faster
than ``max_rate_N_s`` for ``samples`` control samples in a row while polishing.

The whole of a limit (docs/extending.md): its parameters' and state's layouts, its scenario keys
(``[supervisor.force_rate]``; a plugin limit the scenario does not configure is off), its kernel
``check`` and its sentence, and one registration.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field as Key

from polishbot import plugins
from polishbot.kernels import kernel
from polishbot.layout import Field, layout, new
from polishbot.sim.loop.blocks.supervisor import INPUTS

PARAMS = layout(
    "force rate limit parameters",
    Field("enabled", "", "1: checked", "bool"),
    Field("max_rate", "N/s", "the fastest rise allowed"),
    Field("samples", "", "samples in a row above it that trip", "i8"),
)
STATE = layout(
    "force rate limit state",
    Field("last", "N", "the last sample's force"),
    Field("rate", "N/s", "the last rise"),
    Field("above", "", "samples in a row above the rate", "i8"),
)


class ForceRateKeys(plugins.FrozenModel):
    """``[supervisor.force_rate]``."""

    max_rate_N_s: float = Key(2000.0, gt=0, le=1e7, allow_inf_nan=False)
    samples: int = Key(3, ge=1, le=10_000)


@kernel
def check(p: np.ndarray, s: np.ndarray, x: np.ndarray) -> int:
    fn = x[INPUTS.fn]
    rate = (fn - s[STATE.last]) / x[INPUTS.dt]
    s[STATE.last], s[STATE.rate] = fn, rate
    polishing = x[INPUTS.phase] == 2.0 and x[INPUTS.touched] != 0.0
    s[STATE.above] = s[STATE.above] + 1.0 if (polishing and rate > p[PARAMS.max_rate]) else 0.0
    if x[INPUTS.checking] == 0.0 or p[PARAMS.enabled] == 0.0:
        return 0
    return 1 if s[STATE.above] >= p[PARAMS.samples] else 0


def build(limits: Any, keys: ForceRateKeys) -> np.ndarray:
    return new(PARAMS, enabled=1.0, max_rate=keys.max_rate_N_s, samples=float(keys.samples))


def message(p: dict[str, Any], s: dict[str, Any], x: dict[str, Any], detail: int) -> str:
    return f"the contact force rose at {s['rate']:.4g} N/s, faster than {p['max_rate']:.4g} N/s"


LIMIT = plugins.Limit(
    name="force-rate",
    params=PARAMS,
    state=STATE,
    build=build,
    check=check,
    message=message,
    config=ForceRateKeys,
    doc="the contact force rising faster than allowed",
)
