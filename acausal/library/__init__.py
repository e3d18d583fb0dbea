"""The standard library: generic lumped components, one home for each.

``electrical``, ``translational``, ``rotational``, ``thermal`` (heat capacity, conductance,
fixed temperature and heat flow) and ``signals`` (sources, gains, first-order and
state-space blocks, the limited PID ``LimPID``), written in the acausal language the way a
user would write them; they import only :mod:`acausal.lang`, :mod:`acausal.connectors`,
:mod:`acausal.math` and :mod:`acausal.functions`. Domain libraries such as
:mod:`acausal.components.srpv` use these parts instead of copying them. ``demos`` holds
small complete models for the docs and the tests. ``hybrid`` holds what the hybrid parts
of the domain modules share (the Coulomb friction mode logic of the friction elements and
the clutch); the ideal diode and switches, the relay, the sampled blocks and the event
sources live in their domain modules.
"""

from acausal.library import electrical, hybrid, rotational, signals, thermal, translational

__all__ = ["electrical", "hybrid", "rotational", "signals", "thermal", "translational"]
