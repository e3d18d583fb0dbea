"""API manners of acausal.solvers: exports, numpydoc docstrings, no silent keyword typos."""

from __future__ import annotations

import inspect

import pytest

import acausal.solvers as solvers
from acausal.solvers import reference_problems as ex

PUBLIC_FUNCTIONS = ["simulate", "initialize", "linearize", "sweep"]


def test_exports():
    for name in ["DAEProblem", "simulate", "initialize", "Result", "linearize", "sweep"]:
        assert name in solvers.__all__ and hasattr(solvers, name)


@pytest.mark.parametrize("name", PUBLIC_FUNCTIONS)
def test_functions_have_numpydoc_sections_for_every_parameter(name):
    fn = getattr(solvers, name)
    doc = inspect.getdoc(fn)
    for section in ("Parameters\n----------", "Returns\n-------", "Raises\n------",
                    "Examples\n--------"):
        assert section in doc, (name, section)
    params = doc.split("Parameters\n----------")[1].split("Returns\n-------")[0]
    for arg in inspect.signature(fn).parameters:
        if arg in ("simulate_kwargs",):
            arg = "**simulate_kwargs"
        assert arg in params, (name, arg)


@pytest.mark.parametrize("cls", [solvers.DAEProblem, solvers.Result,
                                 solvers.InitializationInfo])
def test_classes_are_documented(cls):
    doc = inspect.getdoc(cls)
    assert "Parameters\n----------" in doc or "Attributes\n----------" in doc


def test_unknown_keywords_are_rejected_everywhere():
    P = ex.rc_circuit()
    with pytest.raises(TypeError):
        solvers.simulate(P, 1.0, rtoll=1e-3)
    with pytest.raises(TypeError):
        solvers.initialize(P, steadystate=True)
    with pytest.raises(TypeError):
        solvers.linearize(P, input=["V"])
    with pytest.raises(TypeError, match="rtoll"):
        solvers.sweep(P, {"R": [1.0]}, lambda r: 0.0, 1.0, executor="serial", rtoll=1e-3)


def test_invalid_option_values_are_rejected():
    with pytest.raises(ValueError, match="chunk_wall_time"):
        solvers.simulate(ex.rc_circuit(), 1.0, chunk_wall_time=0)
    with pytest.raises(ValueError, match="rootfinder"):
        solvers.simulate(ex.rc_circuit(True), 1.0, "cvodes", rootfinder="broyden")
