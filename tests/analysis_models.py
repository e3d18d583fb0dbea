"""Models shared by the analysis tests (sensitivities, estimation)."""

from __future__ import annotations

from acausal import Model, connect
from acausal.library.translational import Damper, Fixed, Mass, Spring


class Rig(Model):
    """Library mass on a spring and a damper to a wall (k = 35 N/m, d = 6 N s/m), released
    from 0.1 m at rest."""

    mass = Mass(m=1.0, s={"start": 0.1, "fixed": True}, v={"start": 0.0, "fixed": True})
    spring = Spring(c=35.0)
    damper = Damper(d=6.0)
    wall = Fixed()

    def equations(self):
        connect(self.wall.flange, self.spring.flange_a)
        connect(self.wall.flange, self.damper.flange_a)
        connect(self.spring.flange_b, self.mass.flange_a)
        connect(self.damper.flange_b, self.mass.flange_a)
        return []
