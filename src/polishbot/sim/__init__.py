"""The closed-loop simulation: the continuous plant — arm dynamics, the tool–wall contact with
friction at the contact point, the wall's flexible mode — integrated by RK4 between control
samples (its steps from the plant's physics), and the loop over it, a chain of sampled blocks
(:mod:`polishbot.sim.blocks`) in phases approach, landing, polish and retract; the job
(:mod:`polishbot.sim.job`), the scan of an unknown wall (:mod:`polishbot.sim.scan`), full
coverage and the compare matrix."""

from polishbot.sim.closed_loop import ApproachParams, LoopLog, RetractParams, run_closed_loop
from polishbot.sim.contact import ContactParams, ContactState, WallModeParams, contact_force
from polishbot.sim.plant import ArmPlant, PlantOutputs

__all__ = [
    "ApproachParams",
    "ArmPlant",
    "ContactParams",
    "ContactState",
    "LoopLog",
    "PlantOutputs",
    "RetractParams",
    "WallModeParams",
    "contact_force",
    "run_closed_loop",
]
