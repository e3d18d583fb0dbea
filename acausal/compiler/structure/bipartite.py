"""The structural vocabulary shared by every compiler pass.

A :class:`Structure` is the equation/variable incidence of a flattened model together with the
derivative relations between variables (``x`` -> ``der(x)``) and between equations (``e`` ->
``der(e)``).  Every structural pass (matching, index reduction, BLT sorting, tearing) reads and
writes plain integer indices into these lists, so the passes never touch symbolic expressions and
stay fast on models with 10^5 equations.

Conventions
-----------
* Variables and equations are numbered ``0 .. n-1`` in a deterministic order chosen by the caller
  (component path, then declaration order).
* A derivative is a *separate variable*: ``var_to_diff[x] == j`` means variable ``j`` is
  ``der(x)``.  ``-1`` (:data:`UNMATCHED`) means "no derivative".
* ``solvable[i]`` is the subset of ``incidence[i]`` for which equation ``i`` can be solved
  explicitly (the rule, e.g. "linear with a nonzero constant coefficient", is the symbolic
  layer's decision; the passes only use the result).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # networkx only for inspection: imported when first asked for (0.2 s)
    import networkx as nx

UNMATCHED = -1
"""Marker for "no partner": unmatched vertex, missing derivative."""

def _sorted_unique(items: Iterable[int]) -> list[int]:
    return sorted(set(items))


@dataclass
class Structure:
    """Equation/variable incidence plus derivative relations: the one vocabulary of all passes.

    Parameters
    ----------
    n_vars : int
        Number of variables (including derivative variables such as ``der(x)``).
    incidence : list[list[int]]
        ``incidence[i]`` is the sorted list of variables occurring in equation ``i``.
    solvable : list[list[int]]
        ``solvable[i]`` is the sorted subset of ``incidence[i]`` for which equation ``i`` can be
        solved explicitly.
    var_to_diff : list[int]
        ``var_to_diff[v]`` is the index of the variable that is the time derivative of ``v``, or
        ``-1``.
    eq_to_diff : list[int]
        ``eq_to_diff[i]`` is the index of the equation that is the time derivative of equation
        ``i``, or ``-1``.
    var_names, eq_names : list[str]
        Names used in diagnostics (dotted component paths in practice).

    Examples
    --------
    >>> s = Structure.empty()
    >>> x = s.add_variable("x")
    >>> dx = s.diff_var(x)
    >>> s.add_equation("ode", [x, dx], [dx])
    0
    >>> s.var_names[dx], s.var_to_diff[x] == dx
    ('der(x)', True)
    """

    n_vars: int
    incidence: list[list[int]]
    solvable: list[list[int]]
    var_to_diff: list[int]
    eq_to_diff: list[int]
    var_names: list[str] = field(default_factory=list)
    eq_names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        # Fill in defaults so that hand-built structures only need the incidence.
        if not self.var_names:
            self.var_names = [f"v{j}" for j in range(self.n_vars)]
        if not self.eq_names:
            self.eq_names = [f"e{i}" for i in range(len(self.incidence))]
        if not self.var_to_diff:
            self.var_to_diff = [UNMATCHED] * self.n_vars
        if not self.eq_to_diff:
            self.eq_to_diff = [UNMATCHED] * len(self.incidence)

    # ----------------------------------------------------------------------------------------
    # construction

    @classmethod
    def empty(cls) -> Structure:
        """Return a structure with no variables and no equations, to be filled incrementally."""
        return cls(0, [], [], [], [], [], [])

    @classmethod
    def from_lists(
        cls,
        incidence: Iterable[Iterable[int]],
        n_vars: int,
        *,
        solvable: Iterable[Iterable[int]] | None = None,
        var_to_diff: dict[int, int] | list[int] | None = None,
        eq_to_diff: dict[int, int] | list[int] | None = None,
        var_names: list[str] | None = None,
        eq_names: list[str] | None = None,
    ) -> Structure:
        """Build a validated structure from plain lists (sorting and de-duplicating incidence).

        Parameters
        ----------
        incidence
            Variables of each equation, in any order.
        n_vars
            Number of variables.
        solvable
            Solvable variables of each equation; default: every incident variable.
        var_to_diff, eq_to_diff
            Derivative relations as a full list or a sparse ``{x: der_x}`` mapping.
        var_names, eq_names
            Names; default ``v<j>`` and ``e<i>``.
        """
        inc = [_sorted_unique(row) for row in incidence]
        if solvable is None:
            solv = [list(row) for row in inc]
        else:
            solv = [_sorted_unique(row) for row in solvable]

        def as_list(rel: dict[int, int] | list[int] | None, n: int) -> list[int]:
            if rel is None:
                return [UNMATCHED] * n
            if isinstance(rel, dict):
                out = [UNMATCHED] * n
                for k, d in rel.items():
                    out[k] = d
                return out
            return list(rel)

        s = cls(
            n_vars,
            inc,
            solv,
            as_list(var_to_diff, n_vars),
            as_list(eq_to_diff, len(inc)),
            list(var_names) if var_names else [f"v{j}" for j in range(n_vars)],
            list(eq_names) if eq_names else [f"e{i}" for i in range(len(inc))],
        )
        s.validate()
        return s

    def add_variable(self, name: str) -> int:
        """Append a variable without derivative and return its index."""
        self.var_names.append(name)
        self.var_to_diff.append(UNMATCHED)
        self.n_vars += 1
        return self.n_vars - 1

    def add_equation(self, name: str, incidence: Iterable[int], solvable: Iterable[int]) -> int:
        """Append an equation (incidence and solvable set are sorted and de-duplicated).

        Returns
        -------
        int
            Index of the new equation.
        """
        inc = _sorted_unique(incidence)
        solv = _sorted_unique(solvable)
        self.incidence.append(inc)
        self.solvable.append(solv)
        self.eq_to_diff.append(UNMATCHED)
        self.eq_names.append(name)
        return len(self.incidence) - 1

    def diff_var(self, v: int) -> int:
        """Return the index of ``der(v)``, creating it (named ``"der(<name>)"``) if missing."""
        d = self.var_to_diff[v]
        if d != UNMATCHED:
            return d
        d = self.add_variable(f"der({self.var_names[v]})")
        self.var_to_diff[v] = d
        return d

    # ----------------------------------------------------------------------------------------
    # queries

    @property
    def n_eqs(self) -> int:
        """Number of equations."""
        return len(self.incidence)

    def var_incidence(self) -> list[list[int]]:
        """Return, for each variable, the sorted list of equations it occurs in."""
        out: list[list[int]] = [[] for _ in range(self.n_vars)]
        for i, row in enumerate(self.incidence):
            for v in row:
                out[v].append(i)  # rows visited in index order, so each list is sorted
        return out

    def diff_to_var(self) -> list[int]:
        """Return the inverse of ``var_to_diff``: ``der(x) -> x`` (``-1`` where none)."""
        out = [UNMATCHED] * self.n_vars
        for v, d in enumerate(self.var_to_diff):
            if d != UNMATCHED:
                out[d] = v
        return out

    def diff_to_eq(self) -> list[int]:
        """Return the inverse of ``eq_to_diff``: ``der(e) -> e`` (``-1`` where none)."""
        out = [UNMATCHED] * self.n_eqs
        for i, d in enumerate(self.eq_to_diff):
            if d != UNMATCHED:
                out[d] = i
        return out

    def highest_vars(self) -> list[bool]:
        """Mask of highest-derivative variables (those whose derivative is not a variable)."""
        return [d == UNMATCHED for d in self.var_to_diff]

    def effective_highest_vars(self) -> list[bool]:
        """Mask of the highest derivative of each chain that occurs in some equation.

        Normally the same as :meth:`highest_vars`.  When a derivative variable exists but
        occurs in no equation (``der(x)`` declared, every use of it eliminated), the chain's
        highest *occurring* member is marked instead, as ModelingToolkit does: ``x`` is then
        an algebraic unknown, not a state.  A chain of which nothing occurs keeps its top.
        """
        occurs = [False] * self.n_vars
        for row in self.incidence:
            for v in row:
                occurs[v] = True
        inv = self.diff_to_var()
        mask = [False] * self.n_vars
        for v in range(self.n_vars):
            if inv[v] != UNMATCHED:
                continue
            top = v
            best = v if occurs[v] else UNMATCHED
            while self.var_to_diff[top] != UNMATCHED:
                top = self.var_to_diff[top]
                if occurs[top]:
                    best = top
            mask[top if best == UNMATCHED else best] = True
        return mask

    def highest_eqs(self) -> list[int]:
        """Indices of the equations that have not been differentiated."""
        return [i for i, d in enumerate(self.eq_to_diff) if d == UNMATCHED]

    def roots(self) -> list[int]:
        """For each variable, the undifferentiated variable at the bottom of its derivative chain.

        ``roots()[der(der(x))] == x``; an algebraic variable is its own root.
        """
        inv = self.diff_to_var()
        root = list(range(self.n_vars))
        # Walk each chain upward from its bottom once: linear overall.
        for v in range(self.n_vars):
            if inv[v] == UNMATCHED:
                d = self.var_to_diff[v]
                while d != UNMATCHED:
                    root[d] = v
                    d = self.var_to_diff[d]
        return root

    def copy(self) -> Structure:
        """Return an independent copy (lists of lists are copied one level deep)."""
        return Structure(
            self.n_vars,
            [list(r) for r in self.incidence],
            [list(r) for r in self.solvable],
            list(self.var_to_diff),
            list(self.eq_to_diff),
            list(self.var_names),
            self.eq_names.copy(),  # a list, or graph.EquationNames (printed when read)
        )

    def validate(self) -> None:
        """Check internal consistency; raise ``ValueError`` describing the first problem found.

        Checks lengths, index ranges, sortedness, ``solvable`` being a subset of ``incidence``
        and the derivative maps being injective and acyclic.
        """
        n, m = self.n_vars, self.n_eqs
        if len(self.solvable) != m or len(self.eq_to_diff) != m or len(self.eq_names) != m:
            raise ValueError("solvable, eq_to_diff and eq_names must have one entry per equation")
        if len(self.var_to_diff) != n or len(self.var_names) != n:
            raise ValueError("var_to_diff and var_names must have one entry per variable")
        for i, (row, srow) in enumerate(zip(self.incidence, self.solvable)):
            if any(not 0 <= v < n for v in row):
                raise ValueError(f"equation {self.eq_names[i]!r}: variable index out of range")
            if any(a >= b for a, b in zip(row, row[1:])):
                raise ValueError(f"equation {self.eq_names[i]!r}: incidence not sorted/unique")
            if not set(srow) <= set(row):
                raise ValueError(f"equation {self.eq_names[i]!r}: solvable not within incidence")
        for rel, size, what in ((self.var_to_diff, n, "var_to_diff"),
                                (self.eq_to_diff, m, "eq_to_diff")):
            seen: set[int] = set()
            for k, d in enumerate(rel):
                if d == UNMATCHED:
                    continue
                if not 0 <= d < size or d == k:
                    raise ValueError(f"{what}[{k}] = {d} is out of range")
                if d in seen:
                    raise ValueError(f"{what}: {d} is the derivative of two entries")
                seen.add(d)
            # acyclicity: an injective map without fixed points is acyclic iff every chain
            # started at an entry that is nobody's derivative covers all entries in chains.
            covered = 0
            for k in range(size):
                if k not in seen:
                    d = rel[k]
                    while d != UNMATCHED:
                        covered += 1
                        d = rel[d]
            if covered != len(seen):
                raise ValueError(f"{what} contains a cycle")

    def to_networkx(self) -> nx.Graph:
        """Return the bipartite incidence graph for inspection and cross-checks.

        Nodes are ``("e", i)`` (attribute ``bipartite=0``) and ``("v", j)`` (``bipartite=1``),
        both with a ``name`` attribute; edges carry ``solvable: bool``.
        """
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from((("e", i), {"bipartite": 0, "name": nm})
                         for i, nm in enumerate(self.eq_names))
        g.add_nodes_from((("v", j), {"bipartite": 1, "name": nm})
                         for j, nm in enumerate(self.var_names))
        for i, (row, srow) in enumerate(zip(self.incidence, self.solvable)):
            sset = set(srow)
            g.add_edges_from((("e", i), ("v", v), {"solvable": v in sset}) for v in row)
        return g
