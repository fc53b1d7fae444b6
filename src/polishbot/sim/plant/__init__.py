"""The plant: the arm on its wall (:mod:`~polishbot.sim.plant.arm`), the tool–wall contact and
its laws (:mod:`~polishbot.sim.plant.contact`), the wall's flexible mode
(:mod:`~polishbot.sim.plant.wall`), and the integration's step (:mod:`~polishbot.sim.plant.stepping`)."""

from polishbot.sim.plant.arm import ArmPlant, IntegrationError
from polishbot.sim.plant.contact import ContactParams
from polishbot.sim.plant.stepping import StepChoice, stable_substeps
from polishbot.sim.plant.wall import WallModeParams

__all__ = ["ArmPlant", "ContactParams", "IntegrationError", "StepChoice", "WallModeParams", "stable_substeps"]
