"""FMI 3.0 ``modelDescription.xml`` and ``sources/buildDescription.xml`` of an exported FMU.

The variables are those of FMI 2.0 (:func:`acausal.fmi.model_description.fmu_variables`,
same value references), written as ``Float64`` elements with the unit, bounds, start value
and ``derivative`` (the value reference of the state, FMI 3.0's link) on the variable
itself. FMI 3.0 asks for exactly one independent variable: ``time`` takes the value
reference after the computed variables (:func:`fmi3_extra_references`), and a hybrid
model's event indicators, which ``ModelStructure`` names by value reference, one
``Float64`` each after it. ``ModelStructure`` lists ``Output``, ``ContinuousStateDerivative``,
``InitialUnknown`` and ``EventIndicator`` elements with the same dependency lists as the
FMI 2.0 description (here as value references). The C layer ``fmu3.c`` uses the same
layout.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from datetime import UTC, datetime
from typing import TYPE_CHECKING

from acausal.fmi.model_description import (
    FmuVariable,
    add_units_logs_experiment,
    structured_names,
    value_attributes,
    variable_attributes,
)

if TYPE_CHECKING:
    from acausal.problem import DAEProblem

__all__ = ["fmi3_extra_references", "model_description3_xml", "build_description_xml"]


def fmi3_extra_references(problem: DAEProblem, variables: list[FmuVariable]
                          ) -> tuple[int, list[int]]:
    """The value references of ``time`` and of the event indicators (in ``fmu3.c``:
    ``ACFMU3_TIME_VR = n_p + n_out`` and the ones after it)."""
    n_out = sum(1 for v in variables if v.vr >= problem.n_p)
    time_vr = problem.n_p + n_out
    n_zero = len(problem.events.zero_names) if problem.events is not None else 0
    return time_vr, [time_vr + 1 + k for k in range(n_zero)]


def _float64(parent: ET.Element, v: FmuVariable) -> None:
    attrs = {**variable_attributes(v), **value_attributes(v)}
    ET.SubElement(parent, "Float64", attrs)


def model_description3_xml(problem: DAEProblem, variables: list[FmuVariable], *,
                           model_identifier: str, token: str, description: str = "",
                           tolerance: float = 1e-6, stop_time: float | None = None,
                           dependencies: dict[int, list[int]] | None = None,
                           initial_dependencies: dict[int, list[int]] | None = None) -> bytes:
    """The text of an FMI 3.0 Model Exchange ``modelDescription.xml`` (UTF-8).

    ``token`` is the ``instantiationToken`` (the GUID of the FMI 2.0 export, checked by
    ``fmi3InstantiateModelExchange``); ``dependencies`` and ``initial_dependencies`` are
    the value-reference lists of :mod:`acausal.fmi.export` (absent: every known)."""
    P = problem
    time_vr, indicator_vrs = fmi3_extra_references(P, variables)
    names = [v.name for v in variables]
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": P.name, "instantiationToken": token,
        "description": description or f"{P.name}, exported by acausal",
        "generationTool": "acausal",
        "generationDateAndTime": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "structured" if structured_names(names) else "flat"})
    ET.SubElement(root, "ModelExchange", {
        "modelIdentifier": model_identifier, "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true", "providesDirectionalDerivatives": "true",
        "needsCompletedIntegratorStep": "false"})
    add_units_logs_experiment(root, {v.unit for v in variables if v.unit} | {"s"},  # of time
                              tolerance, stop_time, solver_log=False)
    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", {"name": "time", "valueReference": str(time_vr),
                                  "description": "simulation time",
                                  "causality": "independent", "variability": "continuous",
                                  "unit": "s"})
    state_vr = {v.state: v.vr for v in variables if v.state >= 0}
    for v in variables:
        _float64(mv, v)
        if v.derivative_of >= 0:
            mv[-1].set("derivative", str(state_vr[v.derivative_of]))
    zero_names = P.events.zero_names if P.events is not None else []
    for k, vr in enumerate(indicator_vrs):
        ET.SubElement(mv, "Float64", {
            "name": f"_event_indicator_{k}", "valueReference": str(vr),
            "description": f"event indicator of {zero_names[k]}", "causality": "local",
            "variability": "continuous", "initial": "calculated"})
    ms = ET.SubElement(root, "ModelStructure")
    outs = [v.vr for v in variables if v.causality == "output"]
    ders = [v.vr for v in variables if v.derivative_of >= 0]
    initial = [v.vr for v in variables
               if (v.causality == "output" and v.initial in ("approx", "calculated"))
               or v.derivative_of >= 0 or (v.state >= 0 and v.initial == "approx")]
    for tag, vrs, deps in (("Output", outs, dependencies or {}),
                           ("ContinuousStateDerivative", ders, dependencies or {}),
                           ("InitialUnknown", initial, initial_dependencies or {}),
                           ("EventIndicator", indicator_vrs, {})):
        for vr in vrs:
            attrs = {"valueReference": str(vr)}
            if vr in deps:
                attrs["dependencies"] = " ".join(str(d) for d in sorted(deps[vr]))
            ET.SubElement(ms, tag, attrs)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def build_description_xml(model_identifier: str, source_files: list[str]) -> bytes:
    """``sources/buildDescription.xml`` (FMI 3.0's list of the C files that build the
    binary, with ``sources/`` as the include directory)."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    conf = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = ET.SubElement(conf, "SourceFileSet", {"language": "C99"})
    for f in source_files:
        ET.SubElement(files, "SourceFile", name=f)
    ET.SubElement(files, "IncludeDirectory", name=".")
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
