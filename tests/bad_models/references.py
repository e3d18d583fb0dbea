"""Networks with no reference potential, and equations printed as written (issue 15, "early,
clear errors").

* a circuit without a ground (and a grounded circuit with a floating loop, and massless
  translational / rotational chains with no fixed flange): the equations fix only
  differences of the potentials, so the system is singular. The error says so first
  (:class:`~acausal.errors.NoReferenceError`), naming the connection sets of the floating
  network, before the structural message (which used to be the only one, with a "best
  guess" list that named something else);
* a grounded circuit singular for another reason (two ideal voltage sources in parallel)
  must not be blamed on a missing reference;
* an SRPV chamber left unconnected: its structural message names the mass and energy
  balances as written in chambers.py, never CasADi's ``@1=...`` shared-subexpression print
  of the flattened equation.

The legal side (a free two-inertia chain with no fixed flange, which is fine because the
angles are states; the grounded circuits) is in ``tests/test_diagnostics_user.py``.
"""

from __future__ import annotations

from acausal import Model, connect
from acausal.components.srpv.chambers import Chamber
from acausal.errors import NoReferenceError, StructurallySingularError
from acausal.library import rotational as rot
from acausal.library import translational as tr
from acausal.library.electrical import Capacitor, ConstantVoltage, Ground, Resistor
from tests.bad_models import Case, eq_line

SSE = StructurallySingularError


class RCWithoutGround(Model):
    """A source charging a capacitor through a resistor; nothing connected to a Ground."""

    r = Resistor(R=1.0)
    c = Capacitor(C=1.0)
    src = ConstantVoltage(V=1.0)

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.c.p)
        connect(self.c.n, self.src.n)


class GroundedWithFloatingLoop(Model):
    """A grounded RC circuit and, beside it, a resistor-capacitor loop that touches nothing."""

    r = Resistor(R=1.0)
    c = Capacitor(C=1.0)
    src = ConstantVoltage(V=1.0)
    gnd = Ground()
    r2 = Resistor(R=2.0)
    c2 = Capacitor(C=0.5)

    def equations(self):
        connect(self.src.p, self.r.p)
        connect(self.r.n, self.c.p)
        connect(self.c.n, self.src.n)
        connect(self.src.n, self.gnd.p)
        connect(self.r2.p, self.c2.p)
        connect(self.r2.n, self.c2.n)


class SpringsBetweenForces(Model):
    """Two massless springs in series between two opposite constant forces; no Fixed."""

    push = tr.ConstantForce(F=1.0)
    pull = tr.ConstantForce(F=-1.0)
    s1 = tr.Spring(c=10.0)
    s2 = tr.Spring(c=20.0)

    def equations(self):
        connect(self.push.flange, self.s1.flange_a)
        connect(self.s1.flange_b, self.s2.flange_a)
        connect(self.s2.flange_b, self.pull.flange)


class TorsionSpringDrivenFreely(Model):
    """A torque through a torsion spring into a second torque; no inertia, no Fixed."""

    drive = rot.Torque()
    load = rot.Torque()
    spring = rot.Spring(c=5.0)

    def equations(self):
        connect(self.drive.flange, self.spring.flange_a)
        connect(self.spring.flange_b, self.load.flange)
        yield self.drive.tau.u == 1.0
        yield self.load.tau.u == -1.0


class ParallelSources(Model):
    """Two ideal voltage sources in parallel, grounded: singular, but not for want of a
    reference."""

    v1 = ConstantVoltage(V=1.0)
    v2 = ConstantVoltage(V=2.0)
    r = Resistor(R=1.0)
    gnd = Ground()

    def equations(self):
        connect(self.v1.p, self.v2.p)
        connect(self.v1.p, self.r.p)
        connect(self.v1.n, self.v2.n)
        connect(self.r.n, self.v1.n)
        connect(self.v1.n, self.gnd.p)


class LooseChamber(Model):
    """An SRPV chamber with nothing connected: flange, ports and heat ports all loose."""

    tank = Chamber()


def _before_structural(exc: BaseException) -> None:
    msg = str(exc)
    assert msg.index("No reference potential") < msg.index("structurally singular"), msg


def _networks(*expected: tuple[str, ...]):
    """check(): the error's networks are exactly these sets of connectors."""
    def check(exc: BaseException) -> None:
        _before_structural(exc)
        got = sorted(tuple(sorted(n)) for n in exc.networks)
        assert got == sorted(tuple(sorted(n)) for n in expected), got
    return check


def _not_no_reference(exc: BaseException) -> None:
    assert not isinstance(exc, NoReferenceError), str(exc)


CASES = [
    Case("circuit_without_ground", RCWithoutGround, "compile", NoReferenceError,
         contains=("No reference potential", "{src.p, r.p}", "{r.n, c.p}", "{c.n, src.n}",
                   "Ground", "structurally singular",
                   eq_line(RCWithoutGround, "connect(self.c.n, self.src.n)")),
         check=_networks(("src.p", "r.p", "r.n", "c.p", "c.n", "src.n")),
         tags=frozenset({"no_reference"})),
    Case("grounded_circuit_with_floating_loop", GroundedWithFloatingLoop, "compile",
         NoReferenceError,
         contains=("No reference potential", "{r2.p, c2.p}", "{r2.n, c2.n}"),
         not_contains=("{src.p, r.p}", "gnd.p"),
         check=_networks(("r2.p", "c2.p", "r2.n", "c2.n")),
         tags=frozenset({"no_reference"})),
    Case("massless_translational_chain_without_fixed", SpringsBetweenForces, "compile",
         NoReferenceError,
         contains=("No reference potential", "{push.flange, s1.flange_a}",
                   "{s1.flange_b, s2.flange_a}", "{s2.flange_b, pull.flange}", "Fixed"),
         check=_networks(("push.flange", "s1.flange_a", "s1.flange_b", "s2.flange_a",
                          "s2.flange_b", "pull.flange")),
         tags=frozenset({"no_reference"})),
    Case("massless_rotational_chain_without_fixed", TorsionSpringDrivenFreely, "compile",
         NoReferenceError,
         contains=("No reference potential", "{drive.flange, spring.flange_a}",
                   "{spring.flange_b, load.flange}"),
         check=_networks(("drive.flange", "spring.flange_a", "spring.flange_b",
                          "load.flange")),
         tags=frozenset({"no_reference"})),
    Case("grounded_parallel_sources_not_blamed_on_reference", ParallelSources, "compile", SSE,
         contains=("structurally singular",),
         not_contains=("No reference potential",),
         check=_not_no_reference),
    Case("srpv_chamber_unconnected_printed_as_written", LooseChamber, "compile", SSE,
         contains=("der(self.V * rho * md.u(self.T))", "in tank [chambers.py:",
                   "tank.flange unconnected: f = 0"),
         not_contains=("@1=", "@2=")),
]
