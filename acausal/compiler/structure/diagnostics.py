"""Structural diagnostics: the one regularity check and the layout of its messages.

:func:`require_regular` is the matching check behind every "structurally singular" error of
the compiler and of initialization (the model as written, Pantelides' termination criterion,
the system after state selection, the initialization system); the callers only say which
graph and variables count and how to word and locate the diagnosis (a
:class:`SingularContext`). A failed matching is explained with the Dulmage–Mendelsohn
decomposition of :mod:`acausal.compiler.structure.matching`: its over-determined part names
the conflicting equations, its under-determined part the variables no equation determines.
:func:`format_located` lays out every list of equations or variables in a message;
:func:`state_selection_messages` words what the state selection could not do as the model
asked, naming the constraints as written (:func:`constraint_names`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from acausal.compiler.structure.bipartite import UNMATCHED, Structure
from acausal.compiler.structure.matching import (
    DMDecomposition,
    dulmage_mendelsohn,
    maximum_matching,
)
from acausal.errors import Located, NoReferenceError, StructurallySingularError

__all__ = ["SingularContext", "require_regular", "check_pantelides_regular", "format_located",
           "join_names", "named_equations", "named_variables", "by_name_context",
           "constraint_names", "state_selection_messages"]


def named_equations(struct: Structure, eqs: Sequence[int]) -> list[Located]:
    return [Located(struct.eq_names[e], component="", source="") for e in eqs]


def named_variables(struct: Structure, vs: Sequence[int]) -> list[Located]:
    return [Located(struct.var_names[v], component="", source="") for v in vs]


def join_names(items: list[Located], limit: int = 10) -> str:
    shown = ", ".join(x.name for x in items[:limit])
    return shown + (f", ... ({len(items) - limit} more)" if len(items) > limit else "")


def format_located(items: list[Located], limit: int = 12) -> str:
    """One indented line per item; an item without component and source (an index-level
    pass knows only names) is shown by name alone rather than as ``in <top>``."""
    s = "\n".join(f"    {i if i.component or i.source else i.name}" for i in items[:limit])
    if len(items) > limit:
        s += f"\n    ... and {len(items) - limit} more"
    return s


# ------------------------------------------------------------------------------------------
# structural regularity


@dataclass(frozen=True)
class SingularContext:
    """How :func:`require_regular` words and locates a structural singularity.

    The matching and the Dulmage–Mendelsohn split are the same for every check; what differs
    is what the indices mean to the user and which system and stage failed.

    Attributes
    ----------
    locate_eq, locate_var : callable
        Equation / variable index of the checked graph -> :class:`Located` (name, component,
        source line).
    system : str
        ``"model"`` or ``"initialization"`` (also the error's ``system``).
    stage : str
        Appended to "The <system> is structurally singular", e.g. ``" after index
        reduction"``; empty for the check of the model as written.
    counts : callable, optional
        ``counts(n_equations, n_unknowns) -> str``, the count phrase of the headline, given
        the counts of the checked graph (default ``"<n> equations for <m> unknowns"``); a
        function, so that nothing is counted when the check passes.
    behind : callable, optional
        ``behind(overdetermined_eqs) -> list[Located]``: equations hidden inside those (alias
        elimination substituted them); listed after them and added to ``extra_equations``.
    underdetermined : bool
        Report the under-determined part (False where it means nothing: before
        differentiation a highest derivative left unmatched may well be determined later).
    unconnected : sequence of str
        Connectors whose flow was set to zero; named when something is under-determined.
    notes : callable, optional
        ``notes() -> list[str]``: further lines at the end (e.g. unbalanced components).
    cause : callable, optional
        ``cause() -> (lines, networks)``: a cause found only once the check failed, put
        before the headline. With ``networks`` (each a list of connector names: networks
        of potentials with no reference) the error is a
        :class:`~acausal.errors.NoReferenceError`.
    """

    locate_eq: Callable[[int], Located]
    locate_var: Callable[[int], Located]
    system: str = "model"
    stage: str = ""
    counts: Callable[[int, int], str] | None = None
    behind: Callable[[list[int]], list[Located]] | None = None
    underdetermined: bool = True
    unconnected: Sequence[str] = ()
    notes: Callable[[], list[str]] | None = None
    cause: Callable[[], tuple[list[str], list[list[str]]]] | None = None


def require_regular(
    incidence: Sequence[Sequence[int]],
    n_vars: int,
    context: SingularContext,
    *,
    eqs: Sequence[int] | None = None,
    var_allowed: Sequence[bool] | None = None,
    every_var: bool = True,
    initial: tuple[Sequence[int], Sequence[int]] | None = None,
) -> tuple[list[int], list[int]]:
    """Match equations to variables; raise a named diagnosis unless the matching is complete.

    The one structural check behind every "structurally singular" error: the model check
    (each variable identified with its derivatives), Pantelides' termination criterion and
    the check after state selection differ only in the graph, the variables that count and
    the wording in ``context``.

    Parameters
    ----------
    incidence, n_vars, eqs, var_allowed, initial
        The graph, the selection and a warm start, as for :func:`maximum_matching`.
    context : SingularContext
        How to name the equations and variables and word the message.
    every_var : bool
        Also require every allowed variable to be matched (a square, regular system);
        otherwise only every selected equation (surplus variables are allowed).

    Returns
    -------
    eq_match, var_match : list[int]
        The maximum matching found (complete on the selection).

    Raises
    ------
    StructurallySingularError
        ``extra_equations`` is the over-determined part of the Dulmage–Mendelsohn
        decomposition (plus ``context.behind`` of it), ``underdetermined_variables`` the
        under-determined part; ``n_equations`` and ``n_unknowns`` count the selection.
    """
    em, vm = maximum_matching(incidence, n_vars, eqs=eqs, var_allowed=var_allowed,
                              initial=initial)
    n_eq = len(incidence) if eqs is None else len(set(eqs))
    n_unk = n_vars if var_allowed is None else sum(map(bool, var_allowed[:n_vars]))
    size = n_vars - vm.count(UNMATCHED)
    if size == n_eq and (not every_var or size == n_unk):
        return em, vm
    dm = dulmage_mendelsohn(incidence, n_vars, em, vm, eqs=eqs, var_allowed=var_allowed)
    raise _singular_error(dm, n_eq, n_unk, every_var, context)


def _singular_error(dm: DMDecomposition, n_eq: int, n_unk: int, square: bool,
                    ctx: SingularContext) -> StructurallySingularError:
    extra = [ctx.locate_eq(e) for e in dm.overdetermined_eqs]
    under = [ctx.locate_var(v) for v in dm.underdetermined_vars] if ctx.underdetermined else []
    counts = (ctx.counts(n_eq, n_unk) if ctx.counts is not None
              else f"{n_eq} equations for {n_unk} unknowns")
    head = f"The {ctx.system} is structurally singular{ctx.stage}: {counts}."
    if n_eq > n_unk:
        head += f" There are {n_eq - n_unk} equation(s) too many."
    elif n_eq < n_unk and square:  # else surplus unknowns are allowed
        head += f" There are {n_unk - n_eq} equation(s) missing."
    lines = [head]
    if extra:
        lines.append("Over-determined: these equations cannot all hold for their variables "
                     "(one is redundant or conflicting; which one is a best guess):")
        lines.append(format_located(extra))
        if dm.overdetermined_vars:
            lines.append("  ...for the variables: " + ", ".join(
                ctx.locate_var(v).name for v in dm.overdetermined_vars[:12]))
        hidden = ctx.behind(dm.overdetermined_eqs) if ctx.behind is not None else []
        if hidden:
            lines.append("  ...after alias elimination substituted these equations into them "
                         "(the conflict may be among them):")
            lines.append(format_located(hidden))
            extra = extra + hidden
    if under:
        lines.append("Under-determined: no equation determines these variables "
                     "(best guess):")
        lines.append(format_located(under))
        if ctx.unconnected:
            lines.append("Unconnected connectors (their flows were set to zero): " +
                         ", ".join(ctx.unconnected[:12]))
    if ctx.notes is not None:
        lines.extend(ctx.notes())
    cause, networks = ctx.cause() if ctx.cause is not None else ([], [])
    common: dict[str, Any] = dict(system=ctx.system, n_equations=n_eq, n_unknowns=n_unk,
                                  extra_equations=extra, underdetermined_variables=under,
                                  unconnected=list(ctx.unconnected))
    if networks:
        return NoReferenceError("\n".join(cause + lines), networks=networks, **common)
    return StructurallySingularError("\n".join(cause + lines), **common)


def check_pantelides_regular(
    struct: Structure,
    eq_match: Sequence[int] | None = None,
    var_match: Sequence[int] | None = None,
    *,
    every_chain: bool = False,
    context: SingularContext | None = None,
) -> None:
    """Raise unless Pantelides' algorithm will terminate on ``struct``.

    Pantelides' termination criterion: identify every variable with its whole derivative
    chain (``x``, ``der(x)``, ... become one vertex); the algorithm terminates iff every
    highest-order equation can be matched to a distinct chain.  Failing that, the
    over-determined part of the Dulmage–Mendelsohn decomposition names the conflicting
    equations.  With ``every_chain`` it also requires every chain (occurring or not) to be
    matched: the check of a model as written, which must be square.

    Parameters
    ----------
    struct : Structure
        The structure to check.
    eq_match, var_match : sequence of int, optional
        A matching of highest-order equations to highest-derivative variables to warm-start
        from (each matched variable stands for its chain), so that only its unmatched
        equations need searching.
    every_chain : bool
        Require a square, regular chain graph, not only matched equations.
    context : SingularContext, optional
        Wording and locations for the error; its ``locate_var`` gets the chain's base
        variable.  Default: names from ``struct``, a chain named by its highest derivative,
        and a headline saying that differentiating cannot help.

    Raises
    ------
    StructurallySingularError
        With ``extra_equations`` (over-determined part) and ``underdetermined_variables``
        (chains no equation determines).
    """
    roots = struct.roots()
    heqs = struct.highest_eqs()
    n_vars = struct.n_vars
    warm = eq_match is not None and var_match is not None
    every_eq = len(heqs) == struct.n_eqs  # nothing differentiated yet: the usual case
    # duplicates in a row are harmless
    if every_eq:
        chain_inc = [[roots[v] for v in row] for row in struct.incidence]
    else:
        chain_inc = [[] for _ in range(struct.n_eqs)]
        for e in heqs:
            chain_inc[e] = [roots[v] for v in struct.incidence[e]]
    if not warm:
        # rows sorted by chain leave the greedy start of the matching fewer equations to
        # augment (the matching of a 4000-equation RC ladder: 2 ms instead of 5)
        for row in chain_inc:
            row.sort()
    if every_chain:
        chains = [roots[v] == v for v in range(n_vars)]
    else:
        chains = [False] * n_vars  # the chains occurring in a highest-order equation
        for e in heqs:
            for r in chain_inc[e]:
                chains[r] = True
    init = None
    if warm:
        em0 = [UNMATCHED] * struct.n_eqs
        vm0 = [UNMATCHED] * n_vars
        for e in heqs:
            v = eq_match[e]
            if v != UNMATCHED:
                em0[e] = roots[v]
                vm0[roots[v]] = e
        init = (em0, vm0)
    if context is None:
        context = by_name_context(struct, lambda r: _highest_of_chain(struct, r),
                           stage=", even after differentiation",
                           counts=lambda n, m: f"{n} equations for {m} unknowns (counting "
                                               f"each variable together with its derivatives)")
    require_regular(chain_inc, n_vars, context, eqs=None if every_eq else heqs,
                    var_allowed=chains, every_var=every_chain, initial=init)


def by_name_context(struct: Structure, var_of: Callable[[int], int] | None = None,
             **wording: Any) -> SingularContext:
    """A context naming equations and variables (``var_of`` of them) of ``struct`` by name:
    an index-level pass knows no components or source lines."""
    def locate_var(v: int) -> Located:
        return Located(struct.var_names[v if var_of is None else var_of(v)], "", "")

    return SingularContext(lambda e: Located(struct.eq_names[e], "", ""), locate_var,
                           **wording)


def _highest_of_chain(struct: Structure, v: int) -> int:
    """The highest derivative in the chain of ``v``."""
    while struct.var_to_diff[v] != UNMATCHED:
        v = struct.var_to_diff[v]
    return v


# ------------------------------------------------------------------------------------------
# state selection


def constraint_names(eqs: Sequence[int], locate_eq: Callable[[int], Located],
                     antiderivative: Sequence[int], limit: int = 6) -> str:
    """Differentiated equations named as the user wrote them: each by its original equation
    (following ``antiderivative``, equation -> the one it is the derivative of, or
    ``UNMATCHED``) with component and source line and how often it was differentiated;
    duplicates once, at most ``limit``, a very long equation (a multibody frame relation)
    shortened."""
    seen: list[str] = []
    for e in eqs:
        k = 0
        while antiderivative[e] != UNMATCHED:
            e, k = antiderivative[e], k + 1
        loc = locate_eq(e)
        if len(loc.name) > 100:
            loc = Located(loc.name[:97] + "...", loc.component, loc.source)
        times = {0: "", 1: " (differentiated once)"}.get(k, f" (differentiated {k} times)")
        text = f"{loc}{times}"
        if text not in seen:
            seen.append(text)
    more = f"; ... ({len(seen) - limit} more)" if len(seen) > limit else ""
    return "; ".join(seen[:limit]) + more


def state_selection_messages(conflicts: Sequence[Any], var_names: Sequence[str],
                             locate_eq: Callable[[int], Located],
                             locate_var: Callable[[int], Located],
                             antiderivative: Sequence[int]) -> tuple[list[str], list[str]]:
    """The errors (``"always"`` hints that cannot hold) and warnings (``"never"`` hints that
    cannot hold) of :func:`~acausal.compiler.structure.state_selection.hint_conflicts`, each
    naming the variable (with component and source line) and the constraint that decides
    it."""
    errors: list[str] = []
    warns: list[str] = []
    for c in conflicts:
        var = locate_var(c.var)
        name = var_names[c.var]
        at_start = " at the start point" if c.numeric else ""
        eqs = constraint_names(c.eqs, locate_eq, antiderivative)
        if c.hint == "always":
            errors.append(f"{var} has state_select=\"always\" but cannot be a state{at_start}: "
                          f"der({name}) must be a dummy derivative to solve the constraint "
                          f"{eqs}")
        elif c.eqs:
            warns.append(f"{var} has state_select=\"never\" but is a state{at_start}: the "
                         f"constraint {eqs} has fewer equations than candidates and determines "
                         f"others of equal or higher preference as dummies, so {name} must be "
                         f"integrated")
        else:
            warns.append(f"{var} has state_select=\"never\" but is a state: no constraint "
                         f"equation involves der({name}), so it must be integrated")
    return errors, warns
