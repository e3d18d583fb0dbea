"""Pressure reducers of the pneumatic actuator: supply and vent orifice, pilot lag.

Reference: the paper's Section 2.1 (second control loop: "a pneumatic system using two
pressure-reducers keeps the pressure in the upper chamber inside a predefined interval");
srpv-physics.md §2.5 (two orifices with the flow function of Eq. 1 and smooth-step
openings), §2.8 (the tenth actuator state: the pilot lag ``τ_pr·ẏ = p_u − y``) and §3
(A_max = 1.5e-6 m², δ = 3000 Pa, b = 5000 Pa, τ_pr = 0.02 s). The laws are
:func:`~acausal.components.srpv.laws.reducer_openings` and
:func:`~acausal.components.srpv.laws.valve_mass_flow`.
"""

from __future__ import annotations

from collections.abc import Iterator

from acausal.components.srpv import laws
from acausal.components.srpv.medium import Air
from acausal.connectors import FluidPort, RealInput, RealOutput
from acausal.errors import ParameterError
from acausal.lang import (
    Equation,
    Model,
    Parameter,
    StructuralParameter,
    Variable,
    connect,
    der,
    inStream,
)

__all__ = ["ReducerValve", "PressurePilot", "PressureReducers", "REDUCER_MODES"]

#: The two kinds of reducer orifice.
REDUCER_MODES = ("supply", "vent")


class ReducerValve(Model):
    """One pressure-reducer orifice, opened by a sensed pressure (§2.5).

    Opening ``y`` from the sensed pressure ``p_s`` (:func:`~acausal.components.srpv.laws.
    reducer_openings`)::

        supply: y = smooth_step((p_set − δ − p_s)/b)     (opens when p_s drops below the band)
        vent:   y = smooth_step((p_s − p_set − δ)/b)     (opens when p_s rises above it)

    and the compressible orifice flow of Eq. 1 through the area ``A_max·y``
    (:func:`~acausal.components.srpv.laws.valve_mass_flow`, symmetric, regularised over ``dp_lin``),
    with the densities of the gas arriving at each side (``inStream`` temperatures).
    Isenthalpic, no volume.

    Connectors
        ``port_a``, ``port_b``: :class:`FluidPort` (``m_flow`` positive from ``a`` to
        ``b``: for the supply ``a`` is the upstream pipe and ``b`` the upper chamber, for the
        vent ``a`` is the upper chamber and ``b`` the ambient).
        ``p_sensed``: :class:`RealInput`, the sensed (pilot) pressure [Pa].
    States
        none.
    Parameters
        ``p_set`` [Pa] (§2.5: 2.194e5 for V1, 1.116e5 for V2), ``delta`` [Pa] (3000),
        ``band`` [Pa] (5000), ``A_max`` [m²] (1.5e-6), ``dp_lin`` [Pa] (200).
    Structural parameters
        ``mode``: ``"supply"`` or ``"vent"``.
    Replaceable
        ``medium`` (default Air).
    """

    medium = Air
    mode = StructuralParameter("supply", type=str, description="'supply' or 'vent'")
    p_set = Parameter(2.194e5, unit="Pa", min=0.0, description="set pressure")
    delta = Parameter(3000.0, unit="Pa", min=0.0, description="half-width of the interval")
    band = Parameter(5000.0, unit="Pa", min=0.0, description="proportional band")
    A_max = Parameter(1.5e-6, unit="m2", min=0.0, description="orifice area when open")
    dp_lin = Parameter(200.0, unit="Pa", min=0.0, description="linear zone of the flow law")

    port_a = FluidPort()
    port_b = FluidPort()
    p_sensed = RealInput()
    opening = Variable(unit="1", nominal=0.1, description="normalised opening")
    m_flow = Variable(unit="kg/s", nominal=1e-5, description="mass flow rate from a to b")

    def setup(self) -> None:
        if self.mode not in REDUCER_MODES:
            raise ParameterError(f"{self._qual('mode')}: expected one of {REDUCER_MODES}, got "
                                 f"{self.mode!r}", path=self._qual("mode"), value=self.mode)

    def equations(self) -> Iterator[Equation]:
        md = self.medium
        a, b = self.port_a, self.port_b
        y_sup, y_vent = laws.reducer_openings(self.p_sensed.u, self.p_set, self.delta,
                                              self.band)
        yield self.opening == (y_sup if self.mode == "supply" else y_vent)
        rho_a = md.rho(a.p, md.T_from_h(inStream(a.h_outflow)))
        rho_b = md.rho(b.p, md.T_from_h(inStream(b.h_outflow)))
        yield self.m_flow == laws.valve_mass_flow(a.p, b.p, rho_a, rho_b,
                                                  self.A_max * self.opening, md.kappa,
                                                  self.dp_lin)
        yield a.m_flow == self.m_flow
        yield a.m_flow + b.m_flow == 0.0
        yield a.h_outflow == inStream(b.h_outflow)
        yield b.h_outflow == inStream(a.h_outflow)


class PressurePilot(Model):
    """Pilot chamber of the reducers: first-order lag of the sensed pressure (§2.8).

    ``τ·der(p_pilot) = p_in − p_pilot`` and ``y = p_pilot``. It models the damping orifice
    into the reducers' diaphragm chamber (its flow is negligible); both reducers are driven
    by the same pilot signal.

    Connectors
        ``p_in``: :class:`RealInput`, the sensed pressure [Pa];
        ``y``: :class:`RealOutput`, the pilot pressure [Pa].
    States
        ``p_pilot`` [Pa] (start 2e5, fixed; set it to the initial chamber pressure, e.g.
        ``PressurePilot(p_pilot=2.194e5)``).
    Parameters
        ``tau`` [s]: time constant (§3: τ_pr = 0.02).
    """

    tau = Parameter(0.02, unit="s", min=0.0, description="pilot time constant")
    p_in = RealInput()
    y = RealOutput()
    p_pilot = Variable(start=2e5, fixed=True, unit="Pa", nominal=1e5, state_select="prefer",
                       description="pilot pressure")

    def equations(self) -> Iterator[Equation]:
        yield self.tau * der(self.p_pilot) == self.p_in.u - self.p_pilot
        yield self.y.u == self.p_pilot


class PressureReducers(Model):
    """The reducer pair of the pneumatic actuator: supply, vent and their common pilot.

    Keeps the upper-chamber pressure inside ``[p_set − δ, p_set + δ]`` (§2.5): the supply
    orifice feeds the chamber from ``supply`` below the interval, the vent orifice bleeds it
    to ``vent`` above it, both opening over the band ``b`` and both driven by the pilot
    pressure ``y`` (one state: ``τ·ẏ = p_chamber − y``, the tenth actuator state of §2.8),
    which senses the pressure at ``chamber_vent``. Inside the interval the chamber is
    closed (gas spring, proportional action); at the edges the piston creeps (integral
    action).

    The two orifices reach the chamber through two separate ports, to be connected to two
    ports of the upper :class:`~acausal.components.srpv.chambers.Chamber` (``n_ports=2``). Through a
    single shared port the stream mixing rule would make the density of each orifice depend
    on the flow of the other, an algebraic loop (a nonlinear system of size 6, torn to 2);
    with one port each, every connection set has two members and ``inStream`` is explicit,
    as in Modelica.Fluid, where volumes have one port per connection.

    Connectors
        ``supply``: :class:`FluidPort` to the upstream main pipe (e.g. its ``tap_b``).
        ``chamber_supply``: :class:`FluidPort`, supply orifice outlet into the upper chamber.
        ``chamber_vent``: :class:`FluidPort`, vent orifice inlet from the upper chamber
        (also the sensed pressure).
        ``vent``: :class:`FluidPort` to the ambient.
    States
        ``pilot.p_pilot`` [Pa].
    Parameters
        ``p_set`` [Pa] (2.194e5), ``delta`` [Pa] (3000), ``band`` [Pa] (5000),
        ``A_max`` [m²] (1.5e-6, both orifices), ``tau`` [s] (0.02), ``dp_lin`` [Pa] (200).
    Components
        ``pilot`` (:class:`PressurePilot`), ``supply_valve`` and ``vent_valve``
        (:class:`ReducerValve`).
    Replaceable
        ``medium`` (default Air), passed to both orifices.
    """

    medium = Air
    p_set = Parameter(2.194e5, unit="Pa", min=0.0, description="set pressure")
    delta = Parameter(3000.0, unit="Pa", min=0.0, description="half-width of the interval")
    band = Parameter(5000.0, unit="Pa", min=0.0, description="proportional band")
    A_max = Parameter(1.5e-6, unit="m2", min=0.0, description="orifice area when open")
    tau = Parameter(0.02, unit="s", min=0.0, description="pilot time constant")
    dp_lin = Parameter(200.0, unit="Pa", min=0.0, description="linear zone of the flow law")

    supply = FluidPort()
    chamber_supply = FluidPort()
    chamber_vent = FluidPort()
    vent = FluidPort()

    pilot = PressurePilot(tau=lambda parent: parent.tau)
    supply_valve = ReducerValve(
        mode="supply", medium=lambda parent: parent.medium,
        p_set=lambda parent: parent.p_set, delta=lambda parent: parent.delta,
        band=lambda parent: parent.band, A_max=lambda parent: parent.A_max,
        dp_lin=lambda parent: parent.dp_lin)
    vent_valve = ReducerValve(
        mode="vent", medium=lambda parent: parent.medium,
        p_set=lambda parent: parent.p_set, delta=lambda parent: parent.delta,
        band=lambda parent: parent.band, A_max=lambda parent: parent.A_max,
        dp_lin=lambda parent: parent.dp_lin)

    def equations(self) -> Iterator[Equation]:
        yield connect(self.supply, self.supply_valve.port_a)
        yield connect(self.supply_valve.port_b, self.chamber_supply)
        yield connect(self.vent_valve.port_a, self.chamber_vent)
        yield connect(self.vent_valve.port_b, self.vent)
        yield self.pilot.p_in.u == self.chamber_vent.p
        yield connect(self.pilot.y, self.supply_valve.p_sensed)
        yield connect(self.pilot.y, self.vent_valve.p_sensed)
