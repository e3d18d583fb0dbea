"""Networks of potentials with no reference: the usual cause of a "singular" circuit.

A circuit without a ground, a mechanical chain without a fixed flange: the equations fix
only differences of the potentials (voltages, not node potentials), so adding the same
constant to every potential of the network changes no equation, and the system is singular
whatever the structural message says about its equations and unknowns. This module finds
such networks so that the error can say so first, naming the connection sets.

The test (:func:`floating_networks`): let ``S`` be a set of potential variables (members of
kind ``potential`` of connectors). Shifting every potential of ``S`` by the same constant
leaves every equation unchanged to first order iff the Jacobian of the residuals with
respect to ``S`` times the all-ones vector is zero, i.e. every equation's coefficients of
the potentials of ``S`` sum to zero. The largest such ``S`` is a fixed point: start with all
potentials and drop the potentials of every equation whose sum is not zero (a ground
``p.v = 0``, a potential sensor, a temperature-dependent law) until none is left. The sums
are evaluated numerically at two random points of every symbol (a generic point: a
coefficient that vanishes only at special values does not count as zero), relative to the
magnitude of the coefficients, so ``(p.v - n.v)/R`` and ``exp((p.v - n.v)/Vt)`` sum to zero
and ``p.v == 0`` does not. The remaining potentials split into networks (linked by the
equations they share); a network one of whose potentials is differentiated (the angle of an
inertia, the position of a mass, the temperature of a heat capacity) gets its level from
that state's initial value and is not reported.

It only runs when a structural check has already failed, so that compiling a good model
costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from acausal.compiler.frontend.flat import FlatSystem

__all__ = ["FloatingNetwork", "floating_networks", "floating_message"]

#: A potentials' coefficient sum below this fraction of the coefficients' magnitudes is zero.
_RELATIVE_ZERO = 1e-8


@dataclass
class FloatingNetwork:
    """Potentials that the equations fix only up to a common constant.

    Attributes
    ----------
    potentials : list[str]
        The potential variables of the network (``"r.n.v"``), in the flat system's order.
    sets : list[list[str]]
        The connection sets of the network as ``connect()`` made them (connector paths),
        followed by the network's connectors in no set (unconnected), each on its own.
    """

    potentials: list[str]
    sets: list[list[str]]

    def members(self) -> list[str]:
        """Every connector of the network, in the order of :attr:`sets`."""
        return [c for s in self.sets for c in s]


def floating_networks(flat: FlatSystem, *, seed: int = 0) -> list[FloatingNetwork]:
    """The networks of potentials of ``flat`` with no reference (see the module text).

    ``seed`` fixes the random evaluation points (the answer does not depend on it but for
    a coincidence of measure zero).
    """
    pots = [v for v in flat.variables if v.kind == "potential"]
    if not pots or not flat.equations:
        return []
    R = flat.residuals()
    P = ca.vertcat(*[v.symbol for v in pots])
    J = ca.jacobian(R, P)
    rows, cols = (np.asarray(a, dtype=np.int64) for a in J.sparsity().get_triplet())
    if rows.size == 0:
        return []
    values = _at_random_points(J, seed)
    keep = np.ones(len(pots), dtype=bool)
    mag = np.zeros(R.numel())
    for vals in values:
        np.add.at(mag, rows, np.abs(vals))
    while True:
        bad_rows = np.zeros(R.numel(), dtype=bool)
        live = keep[cols]
        for vals in values:
            sums = np.zeros(R.numel())
            np.add.at(sums, rows[live], vals[live])
            bad_rows |= ~(np.abs(sums) <= _RELATIVE_ZERO * np.maximum(mag, 1e-300))
        drop = np.unique(cols[live & bad_rows[rows]])
        if drop.size == 0:
            break
        keep[drop] = False
    if not keep.any():
        return []
    differentiated = {v.derivative_of for v in flat.variables
                      if v.kind == "derivative" and v.derivative_of}
    return [net for net in _networks(flat, pots, keep, rows, cols)
            if not any(p in differentiated for p in net.potentials)]


def _at_random_points(J: ca.SX, seed: int) -> list[np.ndarray]:
    """The nonzeros of ``J`` at two random points of its symbols (values in [0.5, 1.5])."""
    free = ca.symvar(J)
    if not free:
        return [np.asarray(ca.evalf(J).nonzeros(), dtype=float)]
    f = ca.Function("acausal_reference_test", [ca.vertcat(*free)], [J])
    rng = np.random.default_rng(seed)
    out = []
    with np.errstate(all="ignore"):
        for _ in range(2):
            val = f(rng.uniform(0.5, 1.5, len(free)))
            out.append(np.nan_to_num(np.asarray(val.nonzeros(), dtype=float), nan=1.0,
                                     posinf=1.0, neginf=1.0))
    return out


def _networks(flat: FlatSystem, pots: list, keep: np.ndarray, rows: np.ndarray,
              cols: np.ndarray) -> list[FloatingNetwork]:
    """Split the kept potentials into networks linked by shared equations (union-find)."""
    parent = list(range(len(pots)))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    first_in_row: dict[int, int] = {}
    for r, c in zip(rows.tolist(), cols.tolist()):
        if not keep[c]:
            continue
        if r in first_in_row:
            a, b = find(first_in_row[r]), find(c)
            if a != b:
                parent[max(a, b)] = min(a, b)
        else:
            first_in_row[r] = c
    groups: dict[int, list[int]] = {}
    for i in np.flatnonzero(keep).tolist():
        groups.setdefault(find(i), []).append(i)
    set_of: dict[str, int] = {}
    for k, s in enumerate(flat.connection_sets):
        for member in s:
            set_of.setdefault(member.removesuffix(" (outside)"), k)
    out = []
    for idx in groups.values():
        names = [pots[i].name for i in idx]
        connectors = list(dict.fromkeys(pots[i].component for i in idx))
        sets: list[list[str]] = []
        seen: set[int] = set()
        for c in connectors:
            k = set_of.get(c)
            if k is None:
                sets.append([c])
            elif k not in seen:
                seen.add(k)
                sets.append(list(flat.connection_sets[k]))
        out.append(FloatingNetwork(names, sets))
    return out


def floating_message(networks: list[FloatingNetwork], limit: int = 6) -> str:
    """The lines that name each network with no reference and say what to add."""
    lines = []
    for net in networks[:limit]:
        shown = "; ".join("{" + ", ".join(s) + "}" for s in net.sets[:8])
        if len(net.sets) > 8:
            shown += f"; ... ({len(net.sets) - 8} more)"
        lines.append(f"No reference potential: the potentials {_names(net.potentials)} can "
                     f"all be shifted by the same constant without changing any equation, so "
                     f"nothing fixes their level. Connection sets of this network: {shown}. "
                     f"Connect one of them to a reference (a Ground in an electrical circuit, "
                     f"a Fixed flange in a mechanical one, a fixed temperature or pressure).")
    if len(networks) > limit:
        lines.append(f"... and {len(networks) - limit} more networks with no reference.")
    return "\n".join(lines)


def _names(names: list[str], limit: int = 8) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")
