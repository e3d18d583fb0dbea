"""A compiled model as LaTeX: its equations as written, and the BLT-sorted causal form.

:func:`model_latex` renders a :class:`~acausal.compiler.structure.causal.CausalSystem` as
one ``aligned`` environment (``CompiledModel.latex()`` and, in Jupyter,
``CompiledModel._repr_latex_()`` call it):

* the flat equations as written, ``lhs = rhs``, under a heading per component (class name
  given) and per set of connection equations, then the initial equations;
* the causal form in BLT order: the states and dummy derivatives, then each step, an
  assignment ``v := expr`` (the equation solved for its variable by the graph's own
  ``solve_for``, the very expression the code generator uses) or an algebraic system with
  its iteration variables, its inner assignments and its residuals ``0 = r``; last the
  variables alias elimination removed, ``a := ±b`` or a constant.

Expressions go through :func:`acausal.compiler.backend.sympy_bridge.to_sympy_shared`: a
subexpression of at least :data:`SHARED_MIN_SIZE` operations that a group of equations (one
component's, one step's) uses more than once is written once, ``\\xi_k := ...``, before the
group's rows, as CasADi's own printing writes ``@k`` (a Roe flux written out is 1.5 MB of
LaTeX, with its densities and speeds named a few kB). The equations as written keep the
model's operations and their order (no sympy simplification); the causal form lets sympy
simplify (sorted terms, folded constants). They are printed by sympy's LaTeX printer with
the variable names set by :func:`symbol_latex`:

* a dotted path is set upright, as written in the model (``\\mathrm{valve1.port\\_a.p}``);
  a one-letter name without a path (``x``, ``F``) is set italic like any math symbol;
* a trailing array index becomes a subscript: ``frame_a.R[0,1]`` is
  ``\\mathrm{frame\\_a.R}_{0,1}``;
* ``der(...)`` puts a dot over the last segment of the path, two for ``der(der(...))`` and
  ``^{(n)}`` from the third derivative on: ``der(c.v)`` is ``\\mathrm{c.}\\dot{\\mathrm{v}}``
  and ``der(x)`` is ``\\dot{x}``;
* ``inStream(...)`` and other Modelica operators are set as operators,
  ``\\operatorname{inStream}\\left(\\mathrm{port.h\\_outflow}\\right)``; ``time`` is ``t``;
* a named shared subexpression ``@k`` is ``\\xi_{k}``.

sympy is imported by this module and the bridge only; ``import acausal`` does not load it.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

import casadi as ca
import sympy as sp
from sympy.printing.latex import LatexPrinter

from acausal.compiler.backend.statistics import in_subtree
from acausal.compiler.backend.sympy_bridge import to_sympy, to_sympy_shared
from acausal.compiler.structure.causal import CausalSystem
from acausal.errors import OptionError

__all__ = ["FORMS", "NOTEBOOK_MAX_CHARS", "NOTEBOOK_MAX_EQUATIONS", "SHARED_MIN_SIZE",
           "SharedNumbering", "aligned", "causal_lines", "equation_lines", "expression_latex",
           "model_latex", "notebook_latex", "symbol_latex"]

#: What :func:`model_latex` can render.
FORMS = ("both", "equations", "causal")
#: Larger models are not rendered in a notebook (:func:`notebook_latex`): a page of LaTeX
#: that size is slow to typeset and not read; ``CompiledModel.latex(component)`` still is.
NOTEBOOK_MAX_EQUATIONS = 200
NOTEBOOK_MAX_CHARS = 100_000

# -- names --------------------------------------------------------------------------------

_ESCAPES = {"_": r"\_", "#": r"\#", "$": r"\$", "%": r"\%", "&": r"\&", "{": r"\{",
            "}": r"\}", "~": r"\sim{}", "^": r"\wedge{}", "\\": r"\backslash{}"}
_OPERATOR = re.compile(r"^([A-Za-z_][A-Za-z_0-9]*)\((.*)\)$")
_INDEX = re.compile(r"^(.*?)\[([0-9, ]+)\]$")


def _escape(text: str) -> str:
    return "".join(_ESCAPES.get(c, c) for c in text)


def _path_latex(name: str, dots: int) -> str:
    """A dotted path, upright, with ``dots`` time derivatives over its last segment."""
    index = ""
    m = _INDEX.match(name)
    if m:
        name, index = m.group(1), "_{" + m.group(2).replace(" ", "") + "}"
    head, sep, last = name.rpartition(".")
    if not sep and len(last) == 1 and last.isalpha():
        base = last                      # a one-letter name: an ordinary math symbol
    elif dots == 0:
        return r"\mathrm{" + _escape(name) + "}" + index
    else:
        base = r"\mathrm{" + _escape(last) + "}"
    if dots == 1:
        base = r"\dot{" + base + "}"
    elif dots == 2:
        base = r"\ddot{" + base + "}"
    elif dots > 2:
        base = "{" + base + "}^{(" + str(dots) + ")}"
    prefix = r"\mathrm{" + _escape(head + sep) + "}" if sep else ""
    return prefix + base + index


def symbol_latex(name: str) -> str:
    """LaTeX of a flat variable or parameter name (the rule is in the module docstring)."""
    if name == "time":
        return "t"
    if name.startswith("@") and name[1:].isdigit():    # a named shared subexpression
        return r"\xi_{" + name[1:] + "}"
    dots = 0
    inner = name
    while True:
        m = _OPERATOR.match(inner)
        if m is None or m.group(1) != "der":
            break
        dots += 1
        inner = m.group(2)
    m = _OPERATOR.match(inner)
    if m is None:
        return _path_latex(inner, dots)
    # another operator: inStream(...), actualStream(...), ...
    body = (r"\operatorname{" + _escape(m.group(1)) + r"}\left(" + symbol_latex(m.group(2)) +
            r"\right)")
    if dots == 0:
        return body
    if dots == 1:
        return r"\dot{" + body + "}"
    return r"\frac{d^{" + str(dots) + "}}{dt^{" + str(dots) + "}}" + body


# -- expressions --------------------------------------------------------------------------

class _Printer(LatexPrinter):
    """sympy's LaTeX printer with acausal's variable names, printing each distinct
    subexpression once (CasADi graphs share subexpressions; a tree walk would repeat them)."""

    def __init__(self, order: str | None = None) -> None:
        super().__init__({"order": order})
        self._memo: dict[Any, str] = {}

    def _print(self, expr: Any, **kwargs: Any) -> str:
        if kwargs:
            return super()._print(expr, **kwargs)
        try:
            return self._memo[expr]
        except (KeyError, TypeError):
            pass
        out = super()._print(expr)
        try:
            self._memo[expr] = out
        except TypeError:   # pragma: no cover - an unhashable argument (a list)
            pass
        return out

    def _print_Symbol(self, expr: sp.Symbol, style: str = "plain") -> str:
        return symbol_latex(expr.name)


def expression_latex(expr: Any, printer: LatexPrinter | None = None) -> str:
    """LaTeX of a sympy expression, or of a CasADi SX scalar (translated first)."""
    if isinstance(expr, ca.SX):
        expr = to_sympy(expr)[0]
    return (printer or _Printer()).doprint(expr)


# -- the model ----------------------------------------------------------------------------

def _text(s: str) -> str:
    return r"\text{" + _escape(s) + "}"


def _where(component: str) -> str:
    return r"\text{component }\mathrm{" + _escape(component) + "}" if component else \
        r"\text{top level}"


_CONNECTION_KINDS = ("connect", "flow_zero", "stream", "instream")

#: Shared subexpressions with at least this many operations are named ``\xi_k`` and defined
#: once (see :func:`~acausal.compiler.backend.sympy_bridge.to_sympy_shared`).
SHARED_MIN_SIZE = 8


class SharedNumbering:
    """Numbers the named shared subexpressions (``\\xi_k``) so that they are unique within
    one rendering; pass one to several :func:`equation_lines` / :func:`causal_lines` calls
    whose rows go into one document."""

    def __init__(self) -> None:
        self.next = 1

    def translate(self, exprs: list[ca.SX], pr: LatexPrinter, evaluate: bool
                  ) -> tuple[list[str], list[str]]:
        """LaTeX of ``exprs`` and the definition rows of the subexpressions they share."""
        values, defs = to_sympy_shared(exprs, evaluate=evaluate, min_size=SHARED_MIN_SIZE,
                                       first=self.next)
        self.next += len(defs)
        rows = [f"{pr.doprint(a)} &\\mathrel{{:=}} {pr.doprint(d)}" for a, d in defs]
        return [pr.doprint(v) for v in values], rows


def equation_lines(flat: Any, component: str = "", printer: LatexPrinter | None = None,
                   counter: SharedNumbering | None = None) -> list[str]:
    """Rows ``lhs &= rhs`` of the flat equations in ``component`` (all for ``""``), with a
    heading row for each component (and its class) and each set of connection equations,
    then the initial equations. Expressions are kept as written: no sympy simplification,
    terms and factors in the order of the model (``printer`` should print with
    ``order="none"``); a subexpression a group of equations repeats is defined once, after
    the group's heading, as ``\\xi_k := ...``."""
    pr = printer or _Printer("none")
    cnt = counter or SharedNumbering()
    classes = {b["component"]: b["cls"] for b in getattr(flat, "balance", ())
               if "component" in b and "cls" in b}
    sections = (("Equations", [e for e in flat.equations
                               if in_subtree(e.component, component)]),
                ("Initial equations", [e for e in flat.initial_equations
                                       if in_subtree(e.component, component)]))
    out: list[str] = []
    for title, eqs in sections:
        if not eqs:
            continue
        out.append(r"&\textbf{" + title + "}")
        groups: list[tuple[str, list[Any]]] = []
        last: tuple[str, bool] | None = None
        for e in eqs:
            conn = e.kind in _CONNECTION_KINDS
            if (e.component, conn) != last:
                last = (e.component, conn)
                if conn:
                    heading = r"&\text{connections in the }" + _where(e.component)
                else:
                    cls = classes.get(e.component) or (e.cls if not e.component else "")
                    heading = "&" + _where(e.component) + _text(f" ({cls})" if cls else "")
                groups.append((heading, []))
            groups[-1][1].append(e)
        for heading, group in groups:
            out.append(heading)
            n = len(group)
            tex, defs = cnt.translate([e.lhs for e in group] + [e.rhs for e in group], pr,
                                      evaluate=False)
            out += defs
            for i, e in enumerate(group):
                label = r" &&" + _text(e.label) if e.label else ""
                out.append(f"{tex[i]} &= {tex[n + i]}{label}")
    return out


def _names(g: Any, vars_: Iterable[int]) -> str:
    return ", ".join(symbol_latex(g.variables[v].name) for v in vars_) or r"\text{none}"


def causal_lines(cs: CausalSystem, component: str = "",
                 printer: LatexPrinter | None = None, counter: SharedNumbering | None = None
                 ) -> list[str]:
    """Rows of the causal form of the steps whose equations all lie in ``component``: the
    states, each step in BLT order (a subexpression a step repeats is defined once, before
    the step's rows, as ``\\xi_k := ...``), and the eliminated variables."""
    pr = printer or _Printer()
    cnt = counter or SharedNumbering()
    g = cs.graph

    def var(v: int) -> str:
        return symbol_latex(g.variables[v].name)

    states = [v for v in cs.states if in_subtree(g.variables[v].component, component)]
    dummies = [v for v in cs.selection.dummy_derivatives
               if in_subtree(g.variables[v].component, component)]
    out = [r"&\textbf{Causal form (BLT order)}", r"&\text{states: }" + _names(g, states)]
    if dummies:
        out.append(r"&\text{dummy derivatives: }" + _names(g, dummies))
    for k, st in enumerate(cs.steps):
        if not all(in_subtree(g.origins[e].component, component) for e in st.eqs):
            continue
        if st.kind == "assign":
            (tex,), defs = cnt.translate([g.solve_for(st.eqs[0], st.vars[0])], pr, True)
            out += defs
            out.append(f"{var(st.vars[0])} &\\mathrel{{:=}} {tex} &&[{k}]")
            continue
        t = st.torn
        kind = "linear" if st.linear else "nonlinear"
        out.append(r"&\text{" + f"[{k}] {kind} system of size {st.size}, torn to "
                   f"{st.size_torn}; iteration variables: " + "}" + _names(g, t.tearing_vars))
        tex, defs = cnt.translate([g.solve_for(e, v) for e, v in t.inner] +
                                  [g.residuals[e] for e in t.residual_eqs], pr, True)
        out += defs
        for (_, v), x in zip(t.inner, tex):
            out.append(f"{var(v)} &\\mathrel{{:=}} {x}")
        for x in tex[len(t.inner):]:
            out.append(f"0 &= {x}")
    elim = [el for el in cs.reduced.eliminated.values()
            if in_subtree(el.variable.component, component)]
    if elim:
        out.append(r"&\textbf{Eliminated variables}")
        tex, defs = cnt.translate([el.expr for el in elim], pr, True)
        out += defs
        for el, x in zip(elim, tex):
            out.append(f"{symbol_latex(el.variable.name)} &\\mathrel{{:=}} {x} "
                       f"&&{_text(el.kind.replace('_', ' '))}")
    return out


def aligned(lines: Sequence[str]) -> str:
    """Rows joined into one ``aligned`` environment (for ``$$...$$`` or ``equation*``)."""
    return "\\begin{aligned}\n" + " \\\\\n".join(lines) + "\n\\end{aligned}"


def model_latex(cs: CausalSystem, component: str = "", form: str = "both") -> str:
    """LaTeX of a compiled model, or of its component ``component``.

    Parameters
    ----------
    cs : CausalSystem
        The structural compiler's result (``CompiledModel.causal``).
    component : str
        Dotted path of a component: only its equations and the causal steps whose equations
        all come from it (as in ``report(component)``); ``""``: the whole model.
    form : ``"both"``, ``"equations"`` or ``"causal"``
        The equations as written, the causal form, or both.

    Returns
    -------
    str
        One ``\\begin{aligned} ... \\end{aligned}`` environment.
    """
    if form not in FORMS:
        raise OptionError(f"form={form!r}: expected one of {', '.join(map(repr, FORMS))}")
    lines: list[str] = []
    counter = SharedNumbering()
    if form in ("both", "equations"):
        lines += equation_lines(cs.flat, component, counter=counter)
    if form in ("both", "causal"):
        lines += causal_lines(cs, component, counter=counter)
    return aligned(lines)


def notebook_latex(cs: CausalSystem) -> str | None:
    """``$$``-delimited LaTeX of the whole model for Jupyter's ``_repr_latex_``, or None (the
    notebook then shows the plain ``repr``) for a model with more than
    :data:`NOTEBOOK_MAX_EQUATIONS` flat equations or a rendering longer than
    :data:`NOTEBOOK_MAX_CHARS` characters."""
    if len(cs.flat.equations) + len(cs.flat.initial_equations) > NOTEBOOK_MAX_EQUATIONS:
        return None
    body = model_latex(cs)
    if len(body) > NOTEBOOK_MAX_CHARS:
        return None
    return "$$" + body + "$$"
