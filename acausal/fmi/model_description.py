"""The variables of an exported FMU and its FMI 2.0 ``modelDescription.xml``.

:func:`fmu_variables` lays out the value references of a :class:`~acausal.problem.DAEProblem`
(the C wrapper ``fmu_template.c`` uses the same layout):

* ``0 .. n_p - 1``: the parameters in ``problem.p_names`` order. Top-level inputs
  (``problem.inputs``) are FMI inputs (causality ``input``, variability ``continuous``);
  the discrete variables of a hybrid model are ``local`` (``output`` at the top level),
  variability ``discrete``, ``initial="calculated"`` (the start event computes them); its
  frozen relations (conditions) have no ScalarVariable; the others are parameters,
  ``tunable`` unless a structural decision of the compiler rests on their value
  (``problem.structure``), then ``fixed``;
* ``n_p ..``: every other name of ``problem.outputs`` (states, ``der(state)``, algebraic,
  alias and explicitly solved variables) in that order, computed by the generated function
  ``acfmu_out``. States and the top-level outputs have causality ``output``; the rest is
  ``local``. A state's start value is ``initial="exact"`` when acausal's initialization takes
  it as a condition (fixed, or assumed fixed) and ``"approx"`` otherwise.

:func:`model_description_xml` writes the XML: units (``UnitDefinitions`` with the SI base
exponents of :func:`acausal.units.parse_unit`), start values, bounds, the ``derivative``
links and the ``ModelStructure`` (``Outputs``, ``Derivatives``, ``InitialUnknowns`` with
the dependency lists computed by :mod:`acausal.fmi.export`; an unknown without one, which
FMI 2.0 allows, may depend on every known).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import TYPE_CHECKING

import numpy as np

from acausal.units import parse_unit

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["FmuVariable", "fmu_variables", "model_description_xml", "structured_names",
           "add_units_logs_experiment", "value_attributes", "variable_attributes"]


@dataclass
class FmuVariable:
    """One ScalarVariable: value reference ``vr``, causality, variability, initial, start,
    unit, bounds, ``state`` (index into x or -1) and ``derivative_of`` (state index or -1)."""

    name: str
    vr: int
    causality: str
    variability: str
    initial: str | None
    start: float | None = None
    unit: str = ""
    description: str = ""
    min: float | None = None
    max: float | None = None
    state: int = -1
    derivative_of: int = -1
    extra: dict[str, str] = field(default_factory=dict)


def _finite(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def fmu_variables(problem: DAEProblem, x0: np.ndarray, exact_states: set[int],
                  top_outputs: set[str], descriptions: dict[str, str] | None = None
                  ) -> list[FmuVariable]:
    """The ScalarVariables of `problem` in value-reference order (see the module docstring).

    ``x0`` are the consistent initial states (start values of the states), ``exact_states``
    the indices of the states whose start value is an initial condition, ``top_outputs`` the
    names of the top-level outputs, ``descriptions`` optional texts by name."""
    P = problem
    desc = descriptions or {}
    structural = set()
    if P.structure is not None:
        structural = {n for names in P.structure.parameters for n in names}
    inputs = set(P.inputs)
    ev = P.events
    d_lo = ev.d_offset if ev is not None else P.n_p
    d_var = d_lo + (ev.n_d - ev.n_conditions if ev is not None else 0)
    d_hi = d_lo + (ev.n_d if ev is not None else 0)
    out: list[FmuVariable] = []
    for k, name in enumerate(P.p_names):
        if d_var <= k < d_hi:
            continue  # a frozen relation (condition): internal to the event handling
        if d_lo <= k < d_var:  # a discrete variable: computed by the events
            v = FmuVariable(name, k, "output" if name in top_outputs else "local",
                            "discrete", "calculated")
        elif name in inputs:
            v = FmuVariable(name, k, "input", "continuous", None, float(P.p_values[k]))
        else:
            v = FmuVariable(name, k, "parameter", "fixed" if name in structural else "tunable",
                            "exact", float(P.p_values[k]))
        v.min, v.max = _finite(P.p_min[k]), _finite(P.p_max[k])
        v.unit, v.description = P.units.get(name, ""), desc.get(name, "")
        out.append(v)
    p_set = set(P.p_names)
    state_of = {n: i for i, n in enumerate(P.x_names)}
    der_of = {f"der({n})": i for i, n in enumerate(P.x_names)}
    vr = P.n_p
    for name in P.outputs:
        if name in p_set:
            continue
        where = P.symbol_of(name)
        i = state_of.get(name, -1) if where == ("x", state_of.get(name, -1)) else -1
        if i >= 0:
            v = FmuVariable(name, vr, "output", "continuous",
                            "exact" if i in exact_states else "approx", float(x0[i]), state=i)
        elif name in der_of:
            v = FmuVariable(name, vr, "local", "continuous", "calculated",
                            derivative_of=der_of[name])
            desc.setdefault(name, f"time derivative of {P.x_names[der_of[name]]}")
        else:
            v = FmuVariable(name, vr, "output" if name in top_outputs else "local",
                            "continuous", "calculated")
        lo, hi = P.bounds.get(name, (None, None))
        v.min, v.max = _finite(lo), _finite(hi)
        v.unit, v.description = P.units.get(name, ""), desc.get(name, "")
        out.append(v)
        vr += 1
    return out


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\[\d+(,\d+)*\])?"
                    r"(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+(,\d+)*\])?)*")


def structured_names(names: list[str]) -> bool:
    """Whether every name follows FMI 2.0's ``structured`` naming convention (``a.b[1].c``,
    ``der(a.b)``); otherwise the FMU declares the ``flat`` convention."""
    for n in names:
        inner = n[4:-1] if n.startswith("der(") and n.endswith(")") else n
        if not _IDENT.fullmatch(inner):
            return False
    return True


def _num(v: float) -> str:
    return repr(float(v))


def variable_attributes(v: FmuVariable) -> dict[str, str]:
    """The ``name``, ``valueReference``, ``description``, ``causality``, ``variability``
    and ``initial`` attributes of `v`: FMI 2.0's ``ScalarVariable`` and 3.0's ``Float64``
    carry them alike."""
    attrs = {"name": v.name, "valueReference": str(v.vr)}
    if v.description:
        attrs["description"] = v.description
    attrs["causality"] = v.causality
    attrs["variability"] = v.variability
    if v.initial is not None:
        attrs["initial"] = v.initial
    return attrs


def value_attributes(v: FmuVariable) -> dict[str, str]:
    """The ``unit``, ``min``, ``max`` and ``start`` attributes of `v` (no start where FMI
    forbids one: ``initial="calculated"``), as FMI 2.0's ``Real`` and 3.0's ``Float64``
    elements both carry them."""
    attrs: dict[str, str] = {}
    if v.unit:
        attrs["unit"] = v.unit
    if v.min is not None:
        attrs["min"] = _num(v.min)
    if v.max is not None:
        attrs["max"] = _num(v.max)
    if v.start is not None and v.initial != "calculated":
        attrs["start"] = _num(v.start)
    return attrs


def add_units_logs_experiment(root: ET.Element, units: set[str], tolerance: float,
                              stop_time: float | None, *, solver_log: bool) -> None:
    """Append ``UnitDefinitions`` (of `units`), ``LogCategories`` and ``DefaultExperiment``
    to `root`: the elements the FMI 2.0 and 3.0 model descriptions write alike
    (`solver_log`: the Co-Simulation solver's category)."""
    if units:
        ud = ET.SubElement(root, "UnitDefinitions")
        for text in sorted(units):
            _unit_element(ud, text)
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", name="logStatusError",
                  description="errors: unknown value references, failed solves")
    ET.SubElement(cats, "Category", name="logEvents",
                  description="terminate() of a hybrid model")
    if solver_log:
        ET.SubElement(cats, "Category", name="logSolver",
                      description="Co-Simulation solver statistics (at fmi2Terminate)")
    exp = {"startTime": "0.0", "tolerance": _num(tolerance)}
    if stop_time is not None:
        exp["stopTime"] = _num(stop_time)
    ET.SubElement(root, "DefaultExperiment", exp)


def _unit_element(parent: ET.Element, text: str) -> None:
    u = ET.SubElement(parent, "Unit", name=text)
    try:
        parsed = parse_unit(text)
    except Exception:  # noqa: BLE001 - an unparsable unit is reported by the compiler; here it stays a name
        return
    dims = parsed.dims
    if not all(float(d).is_integer() for d in dims):
        return  # FMI's base-unit exponents are integers: keep only the name
    attrs = {sym: str(int(d)) for sym, d in zip(("m", "kg", "s", "A", "K", "mol", "cd"), dims)
             if d}
    if parsed.scale != 1.0:
        attrs["factor"] = _num(parsed.scale)
    if parsed.offset:
        attrs["offset"] = _num(parsed.offset)
    ET.SubElement(u, "BaseUnit", attrs)


def model_description_xml(problem: DAEProblem, variables: list[FmuVariable], *,
                          model_identifier: str, guid: str, kinds: tuple[str, ...],
                          source_files: list[str], description: str = "",
                          tolerance: float = 1e-6, stop_time: float | None = None,
                          dependencies: dict[int, list[int]] | None = None,
                          initial_dependencies: dict[int, list[int]] | None = None) -> bytes:
    """The text of ``modelDescription.xml`` (UTF-8) for `variables` of `problem`.

    ``kinds`` holds ``"me"`` and/or ``"cs"``; ``source_files`` are the C files of
    ``sources/`` to compile (listed under ``SourceFiles`` of each kind); ``dependencies``
    maps the value reference of a derivative or output to the value references of the
    states and inputs it depends on (absent: depends on every known);
    ``initial_dependencies`` likewise for the ``InitialUnknowns``, on the knowns of the
    initialization (parameters, inputs, states with ``initial="exact"``)."""
    names = [v.name for v in variables]
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": problem.name, "guid": guid,
        "description": description or f"{problem.name}, exported by acausal",
        "generationTool": "acausal",
        "generationDateAndTime": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "structured" if structured_names(names) else "flat",
        "numberOfEventIndicators": str(len(problem.events.zero_names)
                                       if problem.events is not None else 0)})
    common = {"modelIdentifier": model_identifier, "canGetAndSetFMUstate": "true",
              "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true",
              "canNotUseMemoryManagementFunctions": "false",
              "canBeInstantiatedOnlyOncePerProcess": "false", "needsExecutionTool": "false"}
    for kind in kinds:
        if kind == "me":
            el = ET.SubElement(root, "ModelExchange", {**common,
                                                       "completedIntegratorStepNotNeeded":
                                                       "true"})
        else:
            el = ET.SubElement(root, "CoSimulation", {
                **common, "canHandleVariableCommunicationStepSize": "true",
                "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0",
                "canRunAsynchronuously": "false"})
        files = ET.SubElement(el, "SourceFiles")
        for f in source_files:
            ET.SubElement(files, "File", name=f)
    add_units_logs_experiment(root, {v.unit for v in variables if v.unit}, tolerance,
                              stop_time, solver_log=True)
    mv = ET.SubElement(root, "ModelVariables")
    index_of_state: dict[int, int] = {}
    for k, v in enumerate(variables):
        if v.state >= 0:
            index_of_state[v.state] = k + 1
    for v in variables:
        sv = ET.SubElement(mv, "ScalarVariable", variable_attributes(v))
        real = value_attributes(v)
        if v.derivative_of >= 0:
            real["derivative"] = str(index_of_state[v.derivative_of])
        ET.SubElement(sv, "Real", real)
    ms = ET.SubElement(root, "ModelStructure")
    outs = [k + 1 for k, v in enumerate(variables) if v.causality == "output"]
    ders = [k + 1 for k, v in enumerate(variables) if v.derivative_of >= 0]
    initial = sorted(
        {k + 1 for k, v in enumerate(variables)
         if (v.causality == "output" and v.initial in ("approx", "calculated"))
         or v.derivative_of >= 0 or (v.state >= 0 and v.initial == "approx")})
    index_of_vr = {v.vr: k + 1 for k, v in enumerate(variables)}
    for tag, indices, deps in (("Outputs", outs, dependencies or {}),
                               ("Derivatives", ders, dependencies or {}),
                               ("InitialUnknowns", initial, initial_dependencies or {})):
        if indices:
            el = ET.SubElement(ms, tag)
            for i in indices:
                attrs = {"index": str(i)}
                vr = variables[i - 1].vr
                if vr in deps:
                    attrs["dependencies"] = " ".join(
                        str(index_of_vr[d]) for d in sorted(deps[vr], key=index_of_vr.get))
                ET.SubElement(el, "Unknown", attrs)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
