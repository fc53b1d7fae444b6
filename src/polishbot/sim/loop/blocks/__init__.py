"""The sampled blocks of the closed loop, each with its parameters, its own state and its
kernels (in the spirit of Drake's systems): read them one at a time.

=================  ==========================================================
block              what it does each sample
=================  ==========================================================
``sensing``        the query's answer to the tracks, the contact's measurement
``tracker``        one tracked difference of the sensed wall from the drawing
``force``          the bite from the contact force (a registered controller)
``joints``         inverse kinematics, the inner joint loops, saturation
``supervisor``     the safety limits; a violation starts the retract
``deputy``         the deputy body turning the shell (the spiral), its load
=================  ==========================================================

:func:`polishbot.sim.loop.kernel.run` wires them with the phases and the plant.
"""
