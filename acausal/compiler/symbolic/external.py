"""External functions in equations: CasADi Functions that ``SX`` keeps as call nodes.

An imported FMU (:class:`acausal.fmi.FMUFunction`) is a ``casadi.Callback``: a call of it is
one node of an ``SX`` expression graph, evaluated in Python. Two places of the pipeline
need to know that such nodes exist, and ask here:

* the code generator inlines the explicit assignments with :func:`substitute_forward`,
  which is ``casadi.substitute_inplace`` unless a call node is present (CasADi 3.8's
  ``substitute_inplace`` returns one of a call's arguments for the call's output);
* the solvers' C builds (``codegen=True``) refuse a function that calls one
  (:func:`external_calls`): a Python callback has no C code.

Both cost nothing while no external function exists in the process
(:func:`register_external` counts them).
"""

from __future__ import annotations

import casadi as ca

__all__ = ["register_external", "substitute_forward", "external_calls"]


#: Number of external functions (``register_external``) made in this process; while it is 0
#: :func:`substitute_forward` is exactly ``casadi.substitute_inplace``.
_N_EXTERNAL = [0]


def register_external(function: ca.Function) -> ca.Function:
    """Declare that equations may call `function` (a CasADi Function that ``SX`` keeps as a
    call node, such as an FMU's :class:`acausal.fmi.FMUFunction`), so that
    :func:`substitute_forward` takes its exact path; returns `function`."""
    _N_EXTERNAL[0] += 1
    return function


def substitute_forward(syms: list[ca.SX], defs: list[ca.SX], exprs: list[ca.SX]
                       ) -> list[ca.SX]:
    """``casadi.substitute_inplace(syms, defs, exprs, False)[1]``: each definition may use the
    symbols before it; `exprs` with every symbol replaced by its resolved definition.

    CasADi 3.8's ``substitute_inplace`` returns wrong expressions for call nodes (a call's
    output comes back as one of its arguments), so once an external function exists
    (:func:`register_external`) and the expressions contain a call, the definitions are
    resolved by repeated ``casadi.substitute`` (as many rounds as the chain of definitions
    is deep) and substituted once into `exprs`.
    """
    if _N_EXTERNAL[0] == 0 or not _has_call(defs + exprs):
        return list(ca.substitute_inplace(syms, defs, exprs, False)[1])
    v = ca.vertcat(*syms)
    d = ca.vertcat(*defs)
    for _ in range(len(syms) + 1):
        if not ca.depends_on(d, v):
            break
        d = ca.substitute(d, v, d)
    return list(ca.substitute(list(exprs), [v], [d]))


def external_calls(function: ca.Function) -> list[str]:
    """Names of the Python-implemented functions (``casadi.Callback``: an imported FMU) that
    `function` calls: its C code cannot be generated. Empty, at no cost, while no external
    function exists (:func:`register_external`)."""
    if _N_EXTERNAL[0] == 0:
        return []
    return sorted({g.name() for g in function.find_functions()
                   if g.class_name() == "CallbackInternal"})


def _has_call(exprs: list[ca.SX]) -> bool:
    """Whether the expressions contain a call of a CasADi Function (``OP_CALL``)."""
    f = ca.Function("has_call", [], [ca.vertcat(*exprs)], {"allow_free": True})
    return any(f.instruction_id(k) == ca.OP_CALL for k in range(f.n_instructions()))
