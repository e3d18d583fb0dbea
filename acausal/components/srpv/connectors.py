"""The gas-dynamics (stencil) connector of the SRPV pipe, valve and boundary models.

Reference: srpv-physics.md §2.1 (pipes, Roe flux, stencil connector) and §2.2 (valve–pipe
coupling); the paper's Section 2.2 and Figure 3 (Sielemann's stencil connectors).
"""

from __future__ import annotations

from acausal.lang import Connector, Flow, Potential

__all__ = ["GasPort"]


class GasPort(Connector):
    """Stencil connector of 1-D gas dynamics: boundary-cell state and face fluxes.

    The paper's gas-dynamics connectors carry pressure, temperature and velocity of the
    cells next to a connection, so that a finite-volume scheme can compute the flux across
    it (srpv-physics.md §2.1). This connector carries the state of **one** cell (first-order
    stencil, enough for the first-order Roe scheme) and the three fluxes through the face:

    Potentials (equal across a connection)
        ``p`` [Pa], ``T`` [K], ``u`` [m/s]: pressure, temperature and axial velocity of the
        cell of the *volume end* in the connection (see below). ``u`` is measured along the
        pipe axis from ``port_a`` to ``port_b`` of every component, so connections must join
        a ``port_b`` to a ``port_a`` (the flow direction of a chain of components).
    Flows (summed to zero, positive *into* the component)
        ``m_flow`` [kg/s]: mass flow rate through the face.
        ``I_flow`` [N]: axial momentum flow through the face *minus the force of the port
        pressure* ``p·A``, counted positive into the component: the momentum entering is
        ``I_flow + p·A`` at an ``a`` end and ``I_flow − p·A`` at a ``b`` end (axis pointing
        from ``a`` to ``b``). With this definition an unconnected end (all flows zero) is a
        reflecting wall: no mass or energy passes and the wall pushes with the cell pressure.
        ``E_flow`` [W]: total energy flow (enthalpy plus kinetic energy), ``ṁ·h₀``.

    Roles. Like ``port_a``/``port_b`` of Modelica.Fluid's pipe structures, every connection
    joins a **volume end** (a component that sets the potentials to the state of its boundary
    cell and receives the fluxes: the end of a :class:`~acausal.components.srpv.pipe.Pipe` with
    ``port_x_type="volume"``, a :class:`~acausal.components.srpv.boundaries.GasReservoir`) with a
    **flux end** (a component that reads that state and sets the three flows: a pipe end with
    ``port_x_type="face"``, the :class:`~acausal.components.srpv.valve.Valve`, the boundary
    conditions :class:`~acausal.components.srpv.boundaries.PressureBoundary` and
    :class:`~acausal.components.srpv.boundaries.QuadraticOutlet`). So two pipes joined by one
    connection (``volume`` end to ``face`` end) compute the Roe flux of the joining face
    exactly as an interior face: they behave as one longer pipe. Each role writes three
    equations per port, so both are locally balanced (3 potentials, 3 flows).
    """

    p = Potential(unit="Pa", start=1e5, nominal=1e5)
    T = Potential(unit="K", start=293.15, nominal=300.0)
    u = Potential(unit="m/s", start=0.0, nominal=10.0)
    m_flow = Flow(unit="kg/s", nominal=0.1)
    I_flow = Flow(unit="N", nominal=10.0)
    E_flow = Flow(unit="W", nominal=3e4)
