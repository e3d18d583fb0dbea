"""The modelling language: declarations, components, operators and equation recording.

This package is only the language a model is written in; it does not elaborate, flatten or
compile (that is :mod:`acausal.compiler`, which imports the language, never the other way).

* :mod:`acausal.lang.declarations` — ``Variable`` and its connector kinds, ``Parameter``,
  ``Constant``, ``StructuralParameter``, arrays, ``Eq``;
* :mod:`acausal.lang.components` — ``Model``, ``Connector``, ``Component``, ``partial``;
* :mod:`acausal.lang.operators` — ``time``, ``connect``, ``der``, ``inStream``,
  ``actualStream``;
* :mod:`acausal.lang.events` — the hybrid part: ``Discrete``, ``pre``, ``edge``, ``change``,
  ``initial``, ``terminal``, ``sample``, ``when``/``elsewhen``, ``reinit``, ``assert_``,
  ``terminate``, ``if_equation``;
* :mod:`acausal.lang.recording` — :class:`Recorder` and the :func:`recording` context in which
  the operators record what they create (symbols, :class:`Connection` records).
"""

from __future__ import annotations

from acausal.lang.components import Component, ComponentArray, Connector, Model, partial
from acausal.lang.declarations import (
    STATE_SELECT,
    ArrayDecl,
    Constant,
    Declaration,
    Eq,
    Equation,
    Flow,
    Input,
    Output,
    Parameter,
    Potential,
    Stream,
    StructuralParameter,
    Variable,
)
from acausal.lang.events import (
    Discrete,
    When,
    assert_,
    change,
    edge,
    if_equation,
    initial,
    pre,
    reinit,
    sample,
    terminal,
    terminate,
    when,
)
from acausal.lang.operators import actualStream, connect, der, inStream, time
from acausal.lang.recording import Connection, Recorder, active_recorder, recording

__all__ = [
    "time", "Variable", "Potential", "Flow", "Stream", "Input", "Output", "Parameter",
    "Constant", "StructuralParameter", "Connector", "Model", "partial", "connect", "der",
    "inStream", "actualStream", "Eq", "Equation", "ComponentArray", "Component", "Declaration",
    "ArrayDecl", "STATE_SELECT", "Connection", "Recorder", "recording", "active_recorder",
    "Discrete", "When", "pre", "edge", "change", "initial", "terminal", "sample", "when",
    "reinit", "assert_", "terminate", "if_equation",
]
