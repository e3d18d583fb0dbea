"""FMI 2.0 import: a Model Exchange FMU as a causal block inside an acausal model.

:func:`fmu_component` reads an FMU's ``modelDescription.xml`` and returns a
:class:`~acausal.lang.Model` class with one :class:`~acausal.connectors.RealInput` per FMU
input, one :class:`~acausal.connectors.RealOutput` per FMU output, one
:class:`~acausal.lang.Parameter` per real parameter, and one state variable per continuous
state of the FMU. Its equations are

    der(x) == f(time, x, u, p)[0:nx]        y.u == f(time, x, u, p)[nx:]

where ``f`` is one CasADi function (a :class:`casadi.Callback`, :class:`FMUFunction`) that
calls the FMU's binary: ``fmi2SetTime``, ``fmi2SetContinuousStates``, ``fmi2SetReal`` of the
inputs, ``fmi2GetDerivatives`` and ``fmi2GetReal`` of the outputs. CasADi embeds a call of
such a function as one node of an ``SX`` expression graph, so the compiler sees the FMU as
ordinary (nonlinear) equations: matching, BLT and tearing treat it like any other component,
and the integrators get its derivatives from the function's forward mode,
:class:`_FMUForward`: ``fmi2GetDirectionalDerivative`` with seeds on the states and inputs
(one call per direction) when the FMU provides it, central differences otherwise and for
the seeds on time and the parameters (FMI 2.0 gives no derivatives with respect to them).
The rows that ``ModelStructure`` says read no input (no direct feed-through) come from a
second call with the inputs at their start values: the same numbers, but no symbolic
dependency on the inputs, so that a loop closed by acausal components from such an output
back to an input is no algebraic loop for the compiler.

Why not CasADi's own FMU support (``DaeBuilder(name, unzipped_fmu)`` and
``DaeBuilder.create``, whose ``FmuFunction`` calls the binary with the directional
derivatives): tried first, it sets the states with ``fmi2SetReal`` after
``fmi2ExitInitializationMode``, in Event Mode, which FMI 2.0 does not allow (states are set
with ``fmi2SetContinuousStates`` in Continuous-Time Mode). An FMU that enforces the standard,
as acausal's own do, answers ``fmi2Error`` and every evaluation fails. FMPy (the ``fmi``
extra, already needed by the export) reads the model description, unpacks the FMU and
loads the binary; the calling sequence here is the standard one.

Tunable parameters are set in Event Mode; a changed ``fixed`` parameter (or an instance after
an error) resets the instance (``fmi2Reset``) and runs the FMU's initialization again. The
states start from the values the FMU's own initialization computes with the default
parameters (read at import, ``fixed=True``). An FMI call that fails gives NaN values (the
solvers then shorten the step or report the non-finite values); the FMU's log messages are
kept in ``FMUFunction.instance.messages``, not printed.
Nothing here can be generated as C: ``codegen=True`` raises ``SolverError`` naming the FMU
function (:func:`acausal.compiler.symbolic.external.external_calls`), and the functions do
not unpickle (a compiled model with an FMU block cannot be saved or sent to sweep workers).
"""

from __future__ import annotations

import keyword
import re
import shutil
import tempfile
import threading
import weakref
import zipfile
from collections import deque
from collections.abc import Mapping, Sequence
from ctypes import byref, c_double
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import casadi as ca
import numpy as np

from acausal.compiler.symbolic.external import register_external
from acausal.connectors import RealInput, RealOutput
from acausal.errors import FMUImportError, close_names, did_you_mean, optional_import
from acausal.lang import Model, Parameter, Variable
from acausal.lang.operators import der, time
from acausal.units import parse_unit

__all__ = ["FMUBlockInfo", "FMUFunction", "fmu_component"]

#: Largest number of FMU instances one imported FMU keeps (one per parameter vector).
MAX_INSTANCES = 8

#: Names a member of the block may not take (the methods and hooks of a Model).
_RESERVED = {"equations", "initial_equations", "setup", "declare"}


#: The message queues of :func:`fmpy_logger_callbacks`, by ``componentEnvironment``.
_SINKS: dict[int, deque[str]] = {}
#: The one logger (a ctypes callback) acausal hands to FMPy's logger proxy, alive as long
#: as the process.
_LOGGER: list[Any] = []
_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


def fmpy_logger_callbacks(sink: deque[str] | None = None) -> Any:
    """FMI 2.0 callbacks (FMPy's memory functions) whose logger appends an FMU's messages,
    formatted, to `sink` (``"category: message"``; printed like FMPy's when `sink` is None).

    FMPy's C logger proxy (``fmpy.logging``) formats the FMU's printf-style messages and
    passes them to ONE process-wide Python logger, that of the last callbacks it wrapped,
    FMPy's own defaults included. A logger freed while the proxy still points at it (each
    instance's own, once the instance is dropped, or the one ``fmpy.simulate_fmu(logger=...)``
    makes and frees) turns the next message of any FMU in the process into a segmentation
    fault. So acausal wraps one logger for the life of the process, dispatching by
    ``componentEnvironment``, and re-registers it with each call.
    """
    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    if not _LOGGER:
        def log(env: Any, name: bytes, status: int, category: bytes, message: bytes) -> None:
            text = message.decode(errors="replace")
            queue = _SINKS.get(env or 0)
            if queue is None:
                label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
                print(f"[{label}] {text}")
            else:
                queue.append(f"{category.decode(errors='replace')}: {text}")
        _LOGGER.append(fmi2CallbackLoggerTYPE(log))
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER[0]
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    if sink is not None:
        key = len(_SINKS) + 1
        _SINKS[key] = sink
        callbacks.componentEnvironment = key
    try:  # FMPy's C proxy formats the FMU's printf-style messages before the logger
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(callbacks))
    except Exception:  # noqa: BLE001 - without it the messages stay unformatted
        pass
    return callbacks


@dataclass
class FMUBlockInfo:
    """What the import read from an FMU: value references and the names the block uses.

    ``states``, ``inputs``, ``outputs`` and ``parameters`` are lists of ``(fmu_name,
    member_name, value_reference)``; ``derivatives`` the value references of the state
    derivatives in state order; ``x0`` the initial states of the FMU's own initialization
    with the default parameters, ``p0`` the parameters' start values.
    """

    path: Path
    unzipped: Path
    model_name: str
    identifier: str
    guid: str
    directional: bool
    states: list[tuple[str, str, int]]
    derivatives: list[int]
    inputs: list[tuple[str, str, int]]
    outputs: list[tuple[str, str, int]]
    parameters: list[tuple[str, str, int]]
    p0: list[float]
    u0: list[float]
    x0: list[float] = field(default_factory=list)
    #: indices (in `parameters`) of the parameters of variability "fixed"
    fixed_parameters: list[int] = field(default_factory=list)
    #: (output index, input index) pairs of the FMU's dependencies on states and inputs
    dependencies: list[tuple[int, int]] | None = None
    #: ``canBeInstantiatedOnlyOncePerProcess`` of the model description
    once_per_process: bool = False
    #: member name -> unit of the parameters and states (the units acausal can parse)
    units: dict[str, str] = field(default_factory=dict)

    @property
    def n_in(self) -> int:
        """Length of the function's input ``[time, x, u, p]``."""
        return 1 + len(self.states) + len(self.inputs) + len(self.parameters)

    @property
    def n_out(self) -> int:
        """Length of its output ``[der(x), y]``."""
        return len(self.states) + len(self.outputs)

    @property
    def reads_inputs(self) -> list[bool]:
        """Per row of ``[der(x), y]``: whether the FMU declares it depends on an input
        (True for every row when ``ModelStructure`` gives no dependencies)."""
        if self.dependencies is None:
            return [True] * self.n_out
        first = 1 + len(self.states)
        rows = {r for r, c in self.dependencies if first <= c < first + len(self.inputs)}
        return [r in rows for r in range(self.n_out)]


def _fail(path: Path, what: str) -> FMUImportError:
    return FMUImportError(f"FMU {str(path)!r}: {what}")


def _identifier(name: str) -> str:
    """A Python attribute name for an FMU variable name (``"u.u"`` -> ``"u_u"``,
    ``"x[2]"`` -> ``"x_2"``)."""
    s = re.sub(r"_+", "_", re.sub(r"[^0-9A-Za-z_]", "_", name)).strip("_") or "v"
    if s[0].isdigit():
        s = "v_" + s
    if keyword.iskeyword(s) or s in _RESERVED:
        s += "_"
    return s


def _unzip(path: Path) -> Path:
    """The FMU's folder: `path` itself when it is one, else a fresh temporary unpacking."""
    if path.is_dir():
        if not (path / "modelDescription.xml").is_file():
            raise _fail(path, "not an FMU: the folder has no modelDescription.xml")
        return path
    if not path.is_file():
        raise _fail(path, "no such file")
    if not zipfile.is_zipfile(path):
        raise _fail(path, "not an FMU: the file is not a zip archive")
    with zipfile.ZipFile(path) as z:
        if "modelDescription.xml" not in z.namelist():
            raise _fail(path, "not an FMU: the archive has no modelDescription.xml")
        folder = Path(tempfile.mkdtemp(prefix="acausal_fmu_"))
        z.extractall(folder)
    return folder


def _platform_binary(path: Path, folder: Path, identifier: str) -> Path:
    """The FMU's shared library for this machine (FMPy's platform name), or a clear error."""
    fmpy = optional_import("fmpy", "fmi", "FMU import")
    suffix = {"win64": ".dll", "win32": ".dll", "darwin64": ".dylib"}.get(fmpy.platform, ".so")
    binary = folder / "binaries" / fmpy.platform / (identifier + suffix)
    if not binary.is_file():
        have = sorted(p.name for p in (folder / "binaries").glob("*") if p.is_dir())
        raise _fail(path, f"no binary for this platform ({fmpy.platform}: "
                          f"binaries/{fmpy.platform}/{identifier}{suffix} is missing; the FMU "
                          f"has binaries for {have or 'no platform'}); rebuild it from its "
                          f"sources on this machine")
    return binary


def _read(path: Path, rename: Mapping[str, str], parameters: Sequence[str] | None
          ) -> FMUBlockInfo:
    """The :class:`FMUBlockInfo` of the FMU at `path` (unpacked into a temporary folder
    when it is a file; the folder is removed again if the FMU cannot be imported)."""
    optional_import("fmpy", "fmi", "FMU import")
    folder = _unzip(path)
    try:
        return _read_unzipped(path, folder, rename, parameters)
    except BaseException:
        if folder != path:
            shutil.rmtree(folder, ignore_errors=True)
        raise


def _read_unzipped(path: Path, folder: Path, rename: Mapping[str, str],
                   parameters: Sequence[str] | None) -> FMUBlockInfo:
    import fmpy

    xml = folder / "modelDescription.xml"
    try:
        version = ElementTree.parse(xml).getroot().get("fmiVersion", "")
    except ElementTree.ParseError as exc:
        raise _fail(path, f"not an FMU: modelDescription.xml is no XML ({exc})") from None
    if not version.startswith("2."):
        raise _fail(path, f"FMI {version or '(no fmiVersion)'} FMUs are not supported; the "
                          f"import reads FMI 2.0 Model Exchange FMUs")
    try:
        md = fmpy.read_model_description(str(xml), validate=False)
    except Exception as exc:  # noqa: BLE001 - FMPy raises plain exceptions on bad XML
        raise _fail(path, f"not an FMU: modelDescription.xml cannot be read ({exc})") from None
    if md.modelExchange is None:
        raise _fail(path, "a Co-Simulation-only FMU is not supported; the import needs "
                          "Model Exchange (its equations become part of the model)")
    if md.numberOfEventIndicators:
        raise _fail(path, f"the FMU has {md.numberOfEventIndicators} event indicators; "
                          f"hybrid FMUs are not supported yet")
    identifier = md.modelExchange.modelIdentifier
    _platform_binary(path, folder, identifier)

    by_name = {v.name: v for v in md.modelVariables}
    for name in list(rename) + list(parameters or []):
        if name not in by_name:
            raise FMUImportError(
                f"FMU {str(path)!r} has no variable {name!r}"
                + (f" ({did_you_mean(close_names(name, by_name))})"
                   if close_names(name, by_name) else ""))
    derivs = list(md.derivatives)
    state_vars = [d.variable.derivative for d in derivs]
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    pars = [v for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"
            and v.variability in ("fixed", "tunable")]
    if parameters is not None:
        pars = [by_name[n] for n in parameters]
        bad = [v.name for v in pars if v.causality != "parameter" or v.type != "Real"]
        if bad:
            raise FMUImportError(f"FMU {str(path)!r}: {bad} are not real parameters")
    bad = [v.name for v in inputs + outputs if v.type != "Real"]
    if bad:
        raise _fail(path, f"inputs and outputs of type other than Real are not supported: "
                          f"{bad}")

    used: dict[str, str] = {}

    def member(v: Any, suffix: str = "") -> str:
        name = rename.get(v.name) or _identifier(v.name)
        if suffix and name in used:
            name += suffix
        if name in used:
            raise FMUImportError(
                f"FMU {str(path)!r}: the variables {used[name]!r} and {v.name!r} both become "
                f"the member {name!r}; give one another name with rename={{...}}")
        used[name] = v.name
        return name

    def start(v: Any) -> float:
        return float(v.start) if v.start not in (None, "") else 0.0

    def unit(v: Any) -> str:
        text = v.unit or (v.declaredType.unit if v.declaredType is not None else None) or ""
        try:
            return text if text and parse_unit(text) else ""
        except ValueError:
            return ""  # a unit acausal cannot read: the member gets none

    infos = {
        "inputs": [(v.name, member(v), v.valueReference) for v in inputs],
        "outputs": [(v.name, member(v), v.valueReference) for v in outputs],
        "parameters": [(v.name, member(v), v.valueReference) for v in pars],
    }
    infos["states"] = [(v.name, member(v, "_state"), v.valueReference) for v in state_vars]
    index_in = {id(v): 1 + k for k, v in enumerate(state_vars)}
    index_in.update({id(v): 1 + len(state_vars) + k for k, v in enumerate(inputs)})
    deps: list[tuple[int, int]] | None = []
    for row, unknown in enumerate(derivs + [o for o in md.outputs]):
        if unknown.dependencies is None:
            deps = None
            break
        deps.extend((row, index_in[id(d)]) for d in unknown.dependencies if id(d) in index_in)
    out_order = [id(o.variable) for o in md.outputs]
    if deps is not None and out_order != [id(v) for v in outputs]:
        deps = None  # ModelStructure lists outputs in another order: assume dense
    return FMUBlockInfo(
        path=path, unzipped=folder, model_name=md.modelName, identifier=identifier,
        guid=md.guid, directional=bool(md.modelExchange.providesDirectionalDerivative),
        derivatives=[d.variable.valueReference for d in derivs],
        p0=[start(v) for v in pars], u0=[start(v) for v in inputs], dependencies=deps,
        fixed_parameters=[k for k, v in enumerate(pars) if v.variability == "fixed"],
        once_per_process=bool(md.modelExchange.canBeInstantiatedOnlyOncePerProcess),
        units={m: unit(v) for (_, m, _), v in zip(infos["parameters"] + infos["states"],
                                                   pars + state_vars) if unit(v)},
        **infos)


class _Instance:
    """One Model Exchange instance of the FMU, evaluated at ``w = [t, x, u, p]``."""

    def __init__(self, info: FMUBlockInfo) -> None:
        from fmpy.fmi2 import FMU2Model

        self.info = info
        self.lock = threading.Lock()
        self.fmu = FMU2Model(guid=info.guid, unzipDirectory=str(info.unzipped),
                             modelIdentifier=info.identifier, instanceName=info.identifier)
        #: the FMU's last log messages ("status category: message"), for error messages;
        #: kept, not printed (the compiler evaluates the equations at points, such as all
        #: parameters zero, where an FMU may log errors the simulation never meets)
        self.messages: deque[str] = deque(maxlen=20)
        self.fmu.instantiate(callbacks=self._callbacks())
        self.nx = len(info.states)
        self.x_buf = (c_double * max(self.nx, 1))()
        self.dx_buf = (c_double * max(self.nx, 1))()
        self.p: list[float] | None = None
        self.failed = False
        #: indices of the parameters of variability "fixed" (set before initialization only)
        self.fixed = set(info.fixed_parameters)
        self.vr_u = [vr for _, _, vr in info.inputs]
        self.vr_y = [vr for _, _, vr in info.outputs]
        self.vr_p = [vr for _, _, vr in info.parameters]
        self.vr_x = [vr for _, _, vr in info.states]
        self.unknowns = info.derivatives + self.vr_y
        self.knowns = self.vr_x + self.vr_u

    def _callbacks(self) -> Any:
        """FMI callbacks of FMPy's defaults whose logger keeps this instance's messages
        (:func:`fmpy_logger_callbacks`)."""
        return fmpy_logger_callbacks(self.messages)

    def initialize(self, p: Sequence[float], u: Sequence[float]) -> list[float]:
        """Run the FMU's initialization with parameters `p` (and inputs `u`); the states."""
        fmu = self.fmu
        if self.p is not None or self.failed:
            fmu.reset()  # allowed in every state but after fmi2Fatal
        self.p, self.failed = None, True
        fmu.setupExperiment(startTime=0.0)
        if self.vr_p:
            fmu.setReal(self.vr_p, list(p))
        if self.vr_u:
            fmu.setReal(self.vr_u, list(u))
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        self._event_iteration()
        self.p, self.failed = list(p), False
        if self.nx:
            fmu.getContinuousStates(self.x_buf, self.nx)
        return [float(self.x_buf[i]) for i in range(self.nx)]

    def _event_iteration(self) -> None:
        """Event Mode -> Continuous-Time Mode (FMI 2.0, 3.2.2)."""
        for _ in range(100):
            if not self.fmu.newDiscreteStates()[0]:
                break
        self.fmu.enterContinuousTimeMode()

    def _set_parameters(self, p: list[float], u: np.ndarray) -> None:
        """New parameter values: tunable ones in Event Mode, a changed fixed parameter (or
        an instance after an error) by a new initialization."""
        if self.failed or self.p is None or any(
                a != b for k, (a, b) in enumerate(zip(p, self.p)) if k in self.fixed):
            self.initialize(p, u)
            return
        self.fmu.enterEventMode()
        self.fmu.setReal(self.vr_p, p)
        self._event_iteration()
        self.p = list(p)

    def _set(self, w: np.ndarray) -> None:
        nx, nu = self.nx, len(self.vr_u)
        p = [float(v) for v in w[1 + nx + nu:]]
        if p != self.p:
            self._set_parameters(p, w[1 + nx:1 + nx + nu])
        self.fmu.setTime(float(w[0]))
        if nx:
            for i in range(nx):
                self.x_buf[i] = float(w[1 + i])
            self.fmu.setContinuousStates(self.x_buf, nx)
        if nu:
            self.fmu.setReal(self.vr_u, [float(v) for v in w[1 + nx:1 + nx + nu]])

    def evaluate(self, w: np.ndarray) -> np.ndarray:
        """``[der(x), y]`` at ``w``; NaN where the FMU reports an error (the solvers then
        reduce the step or report the non-finite values, as for any model)."""
        from fmpy.fmi1 import FMICallException

        with self.lock:
            out = np.full(self.info.n_out, np.nan)
            try:
                self._set(w)
                if self.nx:
                    self.fmu.getDerivatives(self.dx_buf, self.nx)
                    out[:self.nx] = self.dx_buf[:self.nx]
                if self.vr_y:
                    out[self.nx:] = self.fmu.getReal(self.vr_y)
            except FMICallException:
                self.failed = True
            return out

    def directional(self, w: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """``d[der(x), y] / d[x, u] . seed`` by ``fmi2GetDirectionalDerivative``."""
        from fmpy.fmi1 import FMICallException

        with self.lock:
            try:
                self._set(w)
                return np.asarray(self.fmu.getDirectionalDerivative(
                    self.unknowns, self.knowns, [float(s) for s in seed]), dtype=float)
            except FMICallException:
                self.failed = True
                return np.full(self.info.n_out, np.nan)


class FMUFunction(ca.Callback):
    """The FMU's equations as a CasADi function ``[t, x, u, p] -> [der(x), y]``.

    Evaluated numerically by calling the binary (:class:`_Instance`); its forward
    derivative is :class:`_FMUForward`, whose own derivatives CasADi takes by finite
    differences (second derivatives are needed only by index reduction through the block).
    It is registered with :func:`acausal.compiler.symbolic.external.register_external`,
    which makes the code generation avoid ``casadi.substitute_inplace`` (wrong on call
    nodes in CasADi 3.8).
    """

    def __init__(self, info: FMUBlockInfo) -> None:
        ca.Callback.__init__(self)
        self.info = info
        self.instance = _Instance(info)
        from fmpy.fmi1 import FMICallException

        try:
            info.x0 = self.instance.initialize(info.p0, info.u0)
        except FMICallException as exc:
            log = "; ".join(self.instance.messages)
            raise _fail(info.path, f"its initialization with the default parameters failed "
                                   f"({exc}{'; the FMU logged: ' + log if log else ''})"
                        ) from None
        self._forward: dict[int, _FMUForward] = {}
        self.n_evaluations = 0
        self._pool: dict[tuple[float, ...], _Instance] = {tuple(info.p0): self.instance}
        self._pool_lock = threading.Lock()
        self._max_instances = 1 if info.once_per_process else MAX_INSTANCES
        self.construct(f"fmu_{_identifier(info.identifier)}", {"enable_fd": False})
        register_external(self)
        if info.unzipped != info.path:  # remove the temporary unpacking with the function
            weakref.finalize(self, shutil.rmtree, info.unzipped, True)

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return "w"

    def get_name_out(self, i: int) -> str:
        return "f"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.info.n_in, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.info.n_out, 1)

    def eval(self, arg: list[ca.DM]) -> list[np.ndarray]:
        self.n_evaluations += 1
        w = np.asarray(arg[0], dtype=float).ravel()
        return [self.instance_for(w).evaluate(w)]

    def instance_for(self, w: np.ndarray) -> _Instance:
        """The FMU instance for the parameters of the point `w`: one instance per parameter
        vector (the blocks of one class with different parameters, up to
        :data:`MAX_INSTANCES`, least recently used reused beyond), so that no call has to
        switch parameters; one instance in all if the FMU allows only one per process."""
        key = tuple(w[1 + len(self.info.states) + len(self.info.inputs):].tolist())
        with self._pool_lock:
            inst = self._pool.get(key)
            if inst is None:
                if len(self._pool) < self._max_instances:
                    inst = _Instance(self.info)
                else:
                    inst = self._pool.pop(next(iter(self._pool)))
                self._pool[key] = inst
            else:
                self._pool[key] = self._pool.pop(key)  # most recently used last
            return inst

    def has_forward(self, nfwd: int) -> bool:
        return True

    def get_forward(self, nfwd: int, name: str, inames: list[str], onames: list[str],
                    opts: dict) -> ca.Function:
        fwd = self._forward.get(nfwd)
        if fwd is None:
            fwd = self._forward[nfwd] = _FMUForward(self, nfwd, name, inames, onames, opts)
        return fwd


class _FMUForward(ca.Callback):
    """Forward derivatives of :class:`FMUFunction`: ``(w, f, dw[n_in x nfwd]) -> df``.

    A direction whose seeds are all zero costs nothing: CasADi's ``SX`` differentiation
    seeds a call node with zeros for every unknown the FMU does not read (``der(x)``, its
    own outputs), and those products are evaluated at run time. The seeds on the states and
    inputs go to ``fmi2GetDirectionalDerivative`` (one call per direction) when the FMU
    provides it, those on time and parameters (and all of them otherwise) to a central
    difference. Its own derivatives (second derivatives of the FMU, which only index
    reduction through the block needs) are CasADi's finite differences.
    """

    def __init__(self, parent: FMUFunction, nfwd: int, name: str, inames: list[str],
                 onames: list[str], opts: dict) -> None:
        ca.Callback.__init__(self)
        self.parent = parent
        self.info = parent.info
        self.nfwd = nfwd
        self._names = (list(inames), list(onames))
        self._zero = ca.DM.zeros(self.info.n_out, nfwd)
        self.construct(name, {**opts, "enable_fd": True})

    def get_n_in(self) -> int:
        return 3

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return self._names[0][i]

    def get_name_out(self, i: int) -> str:
        return self._names[1][i]

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = (self.info.n_in, self.info.n_out, self.info.n_in)[i]
        return ca.Sparsity.dense(n, 1 if i < 2 else self.nfwd)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.info.n_out, self.nfwd)

    def eval(self, arg: list[ca.DM]) -> list[Any]:
        if arg[2].is_zero():  # most calls: seeds of unknowns the FMU does not read
            return [self._zero]
        info = self.info
        seeds = np.asarray(arg[2].full(), dtype=float).reshape(info.n_in, self.nfwd)
        out = np.zeros((info.n_out, self.nfwd))
        w = np.asarray(arg[0], dtype=float).ravel()
        inst = self.parent.instance_for(w)
        nxu = len(info.states) + len(info.inputs)
        for k in range(self.nfwd):
            d = seeds[:, k]
            if not np.any(d):
                continue
            rest = d.copy()
            if info.directional and np.any(d[1:1 + nxu]):
                out[:, k] += inst.directional(w, d[1:1 + nxu])
                rest[1:1 + nxu] = 0.0
            if np.any(rest):
                out[:, k] += self._central(inst, w, rest)
        return [out]

    @staticmethod
    def _central(inst: _Instance, w: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Central difference along `d` (step ~ eps^(1/3) of the scale), on the instance of
        the point `w` (a step in a parameter switches its parameters, not the instance)."""
        scale = max(1.0, float(np.max(np.abs(w[d != 0]))))
        h = 6e-6 * scale / float(np.max(np.abs(d)))
        return (inst.evaluate(w + h * d) - inst.evaluate(w - h * d)) / (2.0 * h)


def fmu_component(path: str | Path, *, name: str | None = None,
                  rename: Mapping[str, str] | None = None,
                  parameters: Sequence[str] | None = None) -> type[Model]:
    """Import an FMI 2.0 Model Exchange FMU as a component class of acausal.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (or its unpacked folder).
    name : str, optional
        The class name (default: the FMU's ``modelName``, made an identifier).
    rename : dict, optional
        FMU variable name -> member name, where the default (the name with every character
        that is not a letter, a digit or ``_`` replaced by ``_``: ``"u.u"`` -> ``u_u``) is
        not wanted or two names collide.
    parameters : list of str, optional
        The FMU parameters to expose (default: every real parameter, fixed or tunable).

    Returns
    -------
    type
        A :class:`~acausal.lang.Model` subclass: ``RealInput`` members for the FMU's inputs,
        ``RealOutput`` members for its outputs, a ``Parameter`` per exposed parameter (its
        start value as default) and a ``Variable`` per continuous state (``fixed`` at the
        value of the FMU's initialization; a state whose name an output already takes gets
        the suffix ``_state``). ``cls.fmu_info`` is the :class:`FMUBlockInfo` and
        ``cls.fmu_function`` the :class:`FMUFunction`.

    Raises
    ------
    FMUImportError
        Not an FMU, FMI 3.0 or 1.0, Co-Simulation only, event indicators, no binary for
        this platform, non-real inputs or outputs, or an unknown variable in `rename` or
        `parameters`.
    """
    path = Path(path)
    info = _read(path, dict(rename or {}), parameters)
    try:
        function = FMUFunction(info)
    except BaseException:
        if info.unzipped != path:
            shutil.rmtree(info.unzipped, ignore_errors=True)
        raise
    return _block_class(info, function, name)




def _block_class(info: FMUBlockInfo, function: FMUFunction, name: str | None) -> type[Model]:
    ns: dict[str, Any] = {}
    for _n, member, _ in info.inputs:
        ns[member] = RealInput()
    for _n, member, _ in info.outputs:
        ns[member] = RealOutput()
    for (fmu_name, member, _), p0 in zip(info.parameters, info.p0):
        ns[member] = Parameter(p0, unit=info.units.get(member, ""),
                               description=f"FMU parameter {fmu_name}")
    for (fmu_name, member, _), x0 in zip(info.states, info.x0):
        ns[member] = Variable(start=x0, fixed=True, unit=info.units.get(member, ""),
                              description=f"FMU state {fmu_name}")

    states = [m for _, m, _ in info.states]
    inputs = [m for _, m, _ in info.inputs]
    outputs = [m for _, m, _ in info.outputs]
    params = [m for _, m, _ in info.parameters]

    reads = info.reads_inputs

    def equations(self: Model) -> Any:
        x = [getattr(self, m) for m in states]
        p = [getattr(self, m) for m in params]
        f = function(ca.vertcat(time, *x, *[getattr(self, m).u for m in inputs], *p))
        # the rows that do not read an input are taken from a call with the inputs at
        # their start values: the same numbers, and no structural dependency on the
        # inputs (else an acausal loop from an output back to an input would be an
        # algebraic loop for the compiler, solved by Newton's method at every step)
        f0 = (function(ca.vertcat(time, *x, *info.u0, *p))
              if inputs and not all(reads) else f)
        rows = [f[k] if reads[k] else f0[k] for k in range(info.n_out)]
        for k, m in enumerate(states):
            yield der(getattr(self, m)) == rows[k]
        for k, m in enumerate(outputs):
            yield getattr(self, m).u == rows[len(states) + k]

    ns["equations"] = equations
    ns["__doc__"] = (f"FMU {info.model_name!r} ({info.path.name}) as a causal block: "
                     f"inputs {inputs}, outputs {outputs}, parameters {params}, "
                     f"states {states}.")
    ns["__module__"] = __name__
    ns["fmu_info"] = info
    ns["fmu_function"] = function
    cls_name = name or _identifier(info.model_name)
    return type(cls_name, (Model,), ns)

