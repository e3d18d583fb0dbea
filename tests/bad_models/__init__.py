"""A corpus of deliberately broken models and API misuses (issue 6).

Every entry of :data:`CASES` says how to provoke the error (``trigger``), which exception of
:mod:`acausal.errors` must come out, and which strings its message must contain: the
component path, the variable or equation at fault and, for structural errors, the
``file.py:line`` of the component or equation. ``tests/test_bad_models.py`` runs them all.

Modules, one per kind of fault:

* :mod:`.structural` - over/under-determined systems, singular connections, index problems;
* :mod:`.definition` - mistakes in writing models (connect, equations, der, names);
* :mod:`.parameters` - overrides and parameter values (compile time and simulate time);
* :mod:`.runtime` - initialization, evaluation and solver failures;
* :mod:`.api` - misuse of the compiled model, results, statistics and the command line;
* :mod:`.events` - mistakes in hybrid models (when, reinit, pre, sample, if-equations).
* :mod:`.frictions` - a new user's mistakes that used to fail late or misleadingly (issue
  15): two outputs connected, a class for an instance, Python ``if``/``math`` on symbols.
* :mod:`.references` - networks with no reference potential (no ground), equations shown
  as written (issue 15).

Source lines are computed from the classes themselves (:func:`decl_line`, :func:`eq_line`,
:func:`class_line`), so editing a module does not break the expectations.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Substrings that must never appear in a message: internals the user cannot act on.
FORBIDDEN = ("Traceback (most recent call last)", "casadi/core", ".cpp:", "error_on_fail")

#: Categories the issue requires at least one case of.
REQUIRED_TAGS = frozenset({
    "too_many_equations", "too_few_equations", "variable_in_no_equation",
    "two_equations_same_variable", "unconnected_flow", "inconsistent_potentials", "partial",
    "unknown_override", "parameter_type", "parameter_bounds", "index_not_reducible",
    "inconsistent_initialization", "der_of_parameter", "division_by_zero", "solver_failure",
    "nan",
})


@dataclass(frozen=True)
class Case:
    """One broken model (or misuse) and what its error must look like.

    Attributes
    ----------
    id : str
        Unique test id.
    model : Model class, instance or None
        What is flattened/compiled; None for ``trigger="call"``.
    trigger : str
        ``"flatten"``, ``"compile"``, ``"simulate"`` (compile, then ``simulate(stop_time,
        **kwargs)``), ``"initialize"`` (compile, then ``initialize(**kwargs)``), ``"call"``
        (``call()``) or ``"cli"`` (``acausal.cli.main(argv)`` must print the error and
        return 2).
    exception : type
        Expected exception class from :mod:`acausal.errors` (a subclass is accepted).
    contains : tuple of str
        Substrings the message must contain.
    not_contains : tuple of str
        Substrings it must not contain (besides :data:`FORBIDDEN`).
    check : callable, optional
        ``check(exc)`` asserting structured attributes (``time``, ``variables``...).
    overrides, kwargs : dict
        Compile overrides; keyword arguments of simulate/initialize.
    stop_time : float
        For ``trigger="simulate"``.
    call : callable, optional
        For ``trigger="call"``.
    argv : tuple of str
        For ``trigger="cli"``.
    xfail : str
        Non-empty: a known library bug (strict xfail with this reason).
    timeout : float
        Seconds before the case counts as a hang.
    isolate : bool
        Run in a subprocess that is killed at the timeout (for cases that may spin).
    tags : frozenset of str
        Issue categories covered (see :data:`REQUIRED_TAGS`).
    """

    id: str
    model: Any
    trigger: str
    exception: type
    contains: tuple[str, ...] = ()
    not_contains: tuple[str, ...] = ()
    check: Callable[[BaseException], None] | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    stop_time: float = 1.0
    call: Callable[[], Any] | None = None
    argv: tuple[str, ...] = ()
    xfail: str = ""
    timeout: float = 20.0
    isolate: bool = False
    tags: frozenset[str] = frozenset()


def _short(source: str) -> str:
    path, _, line = source.rpartition(":")
    return f"{Path(path).name}:{line}"


def decl_line(cls: type, name: str) -> str:
    """``file.py:N`` of the declaration ``name`` in ``cls`` (or a base class)."""
    return _short(cls._declarations[name]._source)


def class_line(cls: type) -> str:
    """``file.py:N`` of the ``class`` statement of ``cls``."""
    return _short(cls._class_source)


def eq_line(cls: type, text: str) -> str:
    """``file.py:N`` of the first line of ``cls``'s source that contains ``text``."""
    lines, start = inspect.getsourcelines(cls)
    for k, line in enumerate(lines):
        if text in line:
            return f"{Path(inspect.getsourcefile(cls)).name}:{start + k}"
    raise LookupError(f"{text!r} not in the source of {cls.__name__}")


def _collect() -> list[Case]:
    from tests.bad_models import (
        api,
        definition,
        events,
        frictions,
        parameters,
        references,
        runtime,
        structural,
    )

    cases: list[Case] = []
    for mod in (structural, definition, parameters, runtime, api, events, frictions,
                references):
        cases.extend(mod.CASES)
    return cases


CASES: list[Case] = _collect()
BY_ID: dict[str, Case] = {c.id: c for c in CASES}

__all__ = ["Case", "CASES", "BY_ID", "FORBIDDEN", "REQUIRED_TAGS", "decl_line", "class_line",
           "eq_line"]
