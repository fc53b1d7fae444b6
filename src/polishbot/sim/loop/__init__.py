"""The closed loop of one pass: its sampled blocks (:mod:`~polishbot.sim.loop.blocks`), the
supervisor's limits (:mod:`~polishbot.sim.loop.limits`), the phases
(:mod:`~polishbot.sim.loop.phases`), the loop's kernel (:mod:`~polishbot.sim.loop.kernel`), its
log (:mod:`~polishbot.sim.loop.log`) and the pass run (:mod:`~polishbot.sim.loop.run`)."""

from polishbot.sim.loop.log import LoopLog
from polishbot.sim.loop.phases import PHASES, ApproachParams, RetractParams
from polishbot.sim.loop.run import run_closed_loop

__all__ = ["PHASES", "ApproachParams", "LoopLog", "RetractParams", "run_closed_loop"]
