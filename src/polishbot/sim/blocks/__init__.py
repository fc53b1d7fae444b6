"""The sampled blocks of the closed loop, each with its parameters, its own state and a step
at the control period (in the spirit of Drake's systems): read them one at a time.

=================  ==========================================================
block              what it does each sample
=================  ==========================================================
``SensingBlock``   readings, the wall estimator, the tracks of the sensed wall
``ForceBlock``     the bite from the contact force (PID, HSIC, ExtendedHSIC)
``JointBlock``     inverse kinematics, the inner joint loops, saturation
``Supervisor``     the safety limits; a violation starts the retract
``DeputyBlock``    the deputy body turning the shell (the spiral), its load
``Track``          one tracked difference of the sensed wall from the drawing
=================  ==========================================================

:func:`polishbot.sim.closed_loop.run_closed_loop` wires them with the phases and the plant.
"""

from polishbot.sim.blocks.deputy import DeputyBlock
from polishbot.sim.blocks.force import ForceBlock
from polishbot.sim.blocks.joints import JOINT_CONTROL, JointBlock
from polishbot.sim.blocks.sensing import SensingBlock, SensingLoop, SensingOutput
from polishbot.sim.blocks.supervisor import AbortReason, Supervisor, SupervisorLimits
from polishbot.sim.blocks.tracker import Track, TrackParams

__all__ = [
    "JOINT_CONTROL",
    "AbortReason",
    "DeputyBlock",
    "ForceBlock",
    "JointBlock",
    "SensingBlock",
    "SensingLoop",
    "SensingOutput",
    "Supervisor",
    "SupervisorLimits",
    "Track",
    "TrackParams",
]
