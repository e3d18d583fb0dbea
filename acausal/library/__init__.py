"""A small standard library of lumped components (electrical, translational, rotational,
thermal, signals), written in the acausal language the way a user would write them."""

from acausal.library import electrical, rotational, signals, thermal, translational

__all__ = ["electrical", "rotational", "signals", "thermal", "translational"]
