"""FMI 2.0 export: a compiled model as a Model Exchange and/or Co-Simulation FMU.

The FMU is built from the problem acausal already generates (:class:`~acausal.problem.
DAEProblem`), in the ODE form the CVODES and scipy paths use: the torn blocks ``alg(z, t, x,
p) = 0`` are solved inside the right-hand side, here by a Newton iteration in C on the
CasADi-generated residual and its Jacobian. CasADi generates C for ten functions (one
``acfmu_<name>.c`` each, compiled in parallel): the residual ``acfmu_alg`` and its
Jacobian, the ODE right-hand side, every variable of the model (``acfmu_out``), the
residual and Jacobian of acausal's initialization (:mod:`acausal.solvers.initialization`,
square case), the Jacobians the Co-Simulation solver needs, the forward derivatives of
the residual and of every variable (``fmi2GetDirectionalDerivative``) and the discrete part
of a hybrid model (``acfmu_ev``: zero crossings, one event-iteration step, time events).
A fixed C wrapper implements the fmi2 functions: ``fmu_template.c`` (``fmu.c`` in the
FMU), the Co-Simulation solver RODAS4 ``acfmu_cs.c``, the event iteration
``acfmu_events.c`` and the FMU state ``acfmu_state.c``; ``acfmu_model.h`` holds the
model's sizes, start values and tables. They are compiled with the system C
compiler (``$CC`` or ``gcc``) into
``binaries/<platform>/<modelIdentifier>.so``; every C source, with the standard FMI 2.0
headers taken from FMPy's package, is kept under ``sources/`` so the FMU can be rebuilt.

Initialization inside the FMU (``fmi2ExitInitializationMode``) runs Newton on the same
conditions as :func:`acausal.solvers.initialize` (algebraic equations, initial equations,
fixed start values, start values assumed fixed) from the values consistent with the default
parameters, so changed parameters and start values are honoured. When acausal's
initialization is not square (redundant conditions, solved by least squares), the FMU takes
the initial states computed at export time and solves only the torn blocks.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from acausal.errors import FMUExportError, OptionError, optional_import
from acausal.fmi.model_description import FmuVariable, fmu_variables, model_description_xml
from acausal.fmi.model_description3 import build_description_xml, model_description3_xml
from acausal.problem import DAEProblem
from acausal.solvers.c_build import compiler_flags, unit_flags
from acausal.solvers.initialization import _InitSystem, initialize

__all__ = ["export_fmu", "fmi_headers"]

_HERE = Path(__file__).resolve().parent
_TEMPLATE_FILES = ("fmu_template.c", "acfmu_cs.c", "acfmu_events.c", "acfmu_state.c",
                   "acfmu_internal.h")
_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
_HEADERS3 = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
_KINDS = {"me": ("me",), "cs": ("cs",), "both": ("me", "cs")}


def fmi_headers(version: str = "2.0") -> Path:
    """The folder of the standard FMI 2.0 (or, with ``version="3.0"``, also the FMI 3.0)
    headers in FMPy's package (``fmpy/c-code``)."""
    fmpy = optional_import("fmpy", "fmi", "FMU export")
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    wanted = _HEADERS + (_HEADERS3 if version == "3.0" else ())
    missing = [h for h in wanted if not (folder / h).is_file()]
    if missing:
        raise FMUExportError(f"the FMI {version} headers {missing} are not in FMPy's package "
                             f"({folder}); reinstall fmpy")
    return folder


def _fmi_version(fmi_version: Any) -> str:
    """``"2.0"`` or ``"3.0"`` from the accepted spellings (2, "2", "2.0", 3, "3", "3.0")."""
    text = str(fmi_version)
    if text in ("2", "2.0"):
        return "2.0"
    if text in ("3", "3.0"):
        return "3.0"
    raise OptionError(f"fmi_version={fmi_version!r}: use '2.0' or '3.0'")


def _platform() -> tuple[str, str]:
    """FMI 2.0 platform folder and shared-library suffix of this machine."""
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    if sys.platform.startswith("linux"):
        return f"linux{bits}", ".so"
    if sys.platform == "darwin":
        return f"darwin{bits}", ".dylib"
    raise FMUExportError(f"FMU export builds binaries on Linux and macOS; this is "
                         f"{sys.platform} ({platform.machine()})")


def _platform3() -> tuple[str, str]:
    """FMI 3.0 platform tuple (``<arch>-<os>``, ``x86_64-linux``) and library suffix."""
    _, suffix = _platform()
    machine = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64",
            "aarch64": "aarch64"}.get(machine, machine)
    if sys.maxsize <= 2 ** 32 and arch == "x86_64":
        arch = "x86"
    return f"{arch}-{'linux' if sys.platform.startswith('linux') else 'darwin'}", suffix


def _identifier(name: str) -> str:
    ident = re.sub(r"\W", "_", name)
    return ident if ident and not ident[0].isdigit() else f"m_{ident}"


def _c_array(name: str, ctype: str, values: Any) -> str:
    vals = list(values)
    if ctype == "double":
        body = ", ".join(repr(float(v)) if np.isfinite(v) else ("NAN" if np.isnan(v) else
                         ("INFINITY" if v > 0 else "-INFINITY")) for v in vals)
    elif ctype == "int":
        body = ", ".join(str(int(v)) for v in vals)
    else:
        body = ", ".join(_c_string(str(v)) for v in vals)
    qual = "const char *const" if ctype == "str" else f"const {ctype}"
    return f"static {qual} {name}[] = {{{body or '0'}}};\n"


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _problem_of(model: Any) -> tuple[DAEProblem, Any]:
    if isinstance(model, DAEProblem):
        return model, None
    problem = getattr(model, "problem", None)
    if not isinstance(problem, DAEProblem):
        raise OptionError(f"export_fmu takes a CompiledModel or a DAEProblem, got "
                          f"{type(model).__name__}")
    return problem, model


def _top_outputs(compiled: Any) -> set[str]:
    """Names of the variables of top-level Output connectors (``y = RealOutput()`` in the
    top model gives ``y.y``); empty for a problem without its flat model."""
    if compiled is None or getattr(compiled, "detached", True):
        return set()
    return {v.name for v in compiled.flat.variables
            if v.kind == "output" and "." not in v.component}


def _functions(P: DAEProblem, init: _InitSystem, with_jac: bool) -> list[ca.Function]:
    """The CasADi functions the C wrapper calls (names and signatures fixed there).

    ``acfmu_jac`` (the Jacobians of the Co-Simulation solver, often the largest) is zero
    unless ``with_jac``: Model Exchange never calls it."""
    t, x, z, p = P.t, P.x, P.z, P.p
    p_set = set(P.p_names)
    outs = [e for n, e in P.outputs.items() if n not in p_set]
    out_col = ca.vertcat(*outs) if outs else ca.SX(0, 1)
    dense = ca.densify
    init_args = list(init.res_all.sx_in())
    init_res = init.res_all(*init_args)
    nx, nz = P.n_x, P.n_z
    dx, dz, dp = ca.SX.sym("dx", nx), ca.SX.sym("dz", nz), ca.SX.sym("dp", P.n_p)
    if with_jac:
        jacs = [dense(ca.jacobian(P.ode, x)), dense(ca.jacobian(P.ode, z)),
                dense(ca.jacobian(P.alg, x)), dense(ca.jacobian(P.ode, t)),
                dense(ca.jacobian(P.alg, t))]
    else:
        jacs = [dense(ca.SX(a, b)) for a, b in ((nx, nx), (nx, nz), (nz, nx), (nx, 1), (nz, 1))]
    return [
        _event_function(P),
        ca.Function("acfmu_alg", [z, t, x, p], [P.alg]),
        ca.Function("acfmu_alg_z", [z, t, x, p], [dense(ca.jacobian(P.alg, z))]),
        ca.Function("acfmu_ode", [t, x, z, p], [P.ode]),
        ca.Function("acfmu_out", [t, x, z, p], [out_col]),
        ca.Function("acfmu_init_res", init_args, [init_res]),
        ca.Function("acfmu_init_jac", init_args, [dense(ca.jacobian(init_res, init_args[0]))]),
        ca.Function("acfmu_jac", [t, x, z, p], jacs),
        ca.Function("acfmu_alg_fwd", [z, t, x, p, dx, dp],
                    [ca.jtimes(P.alg, ca.vertcat(x, p), ca.vertcat(dx, dp))]),
        ca.Function("acfmu_out_fwd", [t, x, z, p, dx, dz, dp],
                    [ca.jtimes(out_col, ca.vertcat(x, z, p), ca.vertcat(dx, dz, dp))]),
    ]


def _event_function(P: DAEProblem) -> ca.Function:
    """``acfmu_ev(t, x, z, p, flags) -> (zero, update_d, update_x, terminate, instants)``:
    the discrete part of a hybrid model (:class:`~acausal.problem.EventData`), empty
    columns for a continuous one (``acfmu_events.c`` then does nothing)."""
    ev = P.events
    if ev is None:
        empty = ca.SX(0, 1)
        return ca.Function("acfmu_ev", [P.t, P.x, P.z, P.p, ca.SX.sym("flags", 0)],
                           [empty] * 5)
    instants = ca.SX(ev.time_instants)
    if not instants.numel() and ev.time_events:
        instants = ca.SX(ca.DM([t0 for t0, _ in ev.time_events]))
    return ca.Function("acfmu_ev", [P.t, P.x, P.z, P.p, ev.flags],
                       [ca.SX(e) for e in (ev.zero, ev.update_d, ev.update_x, ev.terminate,
                                           instants)])


def _event_header(P: DAEProblem) -> list[str]:
    """The defines and tables of ``acfmu_events.c`` (all sizes 0 for a continuous model)."""
    ev = P.events
    if ev is None:
        sizes = {"HYBRID": 0, "NZERO": 0, "ND": 0, "DOFF": P.n_p, "NCOND": 0, "NFLAG": 0,
                 "I_INITIAL": -1, "I_TERMINAL": -1, "NSAMPLE": 0, "NTERM": 0, "NINSTANT": 0}
        samples, d_names, messages, zero_cond = [], [], [], []
    else:
        names = ev.flag_names
        sizes = {"HYBRID": 1, "NZERO": len(ev.zero_names), "ND": ev.n_d,
                 "DOFF": ev.d_offset, "NCOND": ev.n_conditions, "NFLAG": len(names),
                 "I_INITIAL": names.index("initial()") if "initial()" in names else -1,
                 "I_TERMINAL": names.index("terminal()") if "terminal()" in names else -1,
                 "NSAMPLE": len(ev.samples), "NTERM": len(ev.terminate_messages),
                 "NINSTANT": len(ev.time_events)}
        samples, d_names, messages = ev.samples, ev.d_names, ev.terminate_messages
        zero_cond = ev.zero_condition
    lines = [f"#define ACFMU_{k} {v}\n" for k, v in sizes.items()]
    lines += [_c_array("ACFMU_SAMPLE_START", "double", [s[0] for s in samples]),
              _c_array("ACFMU_SAMPLE_INTERVAL", "double", [s[1] for s in samples] or [1.0]),
              _c_array("ACFMU_SAMPLE_FLAG", "int", [s[2] for s in samples]),
              _c_array("ACFMU_ZERO_COND", "int", zero_cond),
              _c_array("ACFMU_D_NAMES", "str", d_names or [""]),
              _c_array("ACFMU_TERM_MESSAGES", "str", messages or [""])]
    return lines


def _dependencies(P: DAEProblem, variables: list[FmuVariable]) -> dict[int, list[int]]:
    """Value reference of each derivative and output -> the value references of the knowns
    (states and inputs) it depends on, from CasADi's sparsity of the ODE form: the torn
    blocks are a rootfinder whose sparsity CasADi propagates (block-triangular), so a
    variable depends on what the blocks it reads depend on, not on every state."""
    computed = [v for v in variables if v.vr >= P.n_p]
    wanted = [v for v in computed if v.derivative_of >= 0 or v.causality == "output"]
    if not wanted:
        return {}
    p_index = {n: k for k, n in enumerate(P.p_names)}
    inputs = [p_index[n] for n in P.inputs]
    tm, xm = ca.MX.sym("t"), ca.MX.sym("x", P.n_x)
    um, pm = ca.MX.sym("u", len(inputs)), ca.MX.sym("p", P.n_p)
    p_full = pm
    if inputs:  # the inputs as their own symbols inside the parameter vector
        parts = [pm[k] for k in range(P.n_p)]
        for j, k in enumerate(inputs):
            parts[k] = um[j]
        p_full = ca.vertcat(*parts)
    if P.n_z:
        g = ca.Function("acfmu_dep_alg", [P.z, ca.vertcat(P.t, P.x, P.p)], [P.alg])
        rf = ca.rootfinder("acfmu_dep_rf", "newton", g)
        zm = rf(ca.MX.zeros(P.n_z), ca.vertcat(tm, xm, p_full))
    else:
        zm = ca.MX(0, 1)
    p_set = set(P.p_names)
    exprs = [e for n, e in P.outputs.items() if n not in p_set]
    out = ca.Function("acfmu_dep_out", [P.t, P.x, P.z, P.p], [ca.vertcat(*exprs)])(
        tm, xm, zm, p_full)
    sp = ca.jacobian_sparsity(out, ca.vertcat(xm, um))
    state_vr = {v.state: v.vr for v in computed if v.state >= 0}
    known_vr = [state_vr[i] for i in range(P.n_x)] + inputs
    rows, cols = sp.get_triplet()
    deps: dict[int, set[int]] = {v.vr: set() for v in wanted}
    for r, c in zip(rows, cols):
        vr = P.n_p + r
        if vr in deps:
            deps[vr].add(known_vr[c])
    return {vr: sorted(d) for vr, d in deps.items()}


def _initial_dependencies(P: DAEProblem, init: _InitSystem, variables: list[FmuVariable]
                          ) -> dict[int, list[int]]:
    """Value reference of each computed variable -> the value references of the knowns of
    the initialization it depends on: the parameters, the inputs and the states whose start
    value is an initial condition (``initial="exact"``), from CasADi's sparsity through
    acausal's initialization (a rootfinder on its square system: the block-triangular
    solve of ``w = [x; z]``), then through every variable of the model. Empty when the
    initialization is not square (the FMU then keeps the states computed at export)."""
    if init.newton is None or not init.square:
        return {}
    ev = P.events
    d_lo = ev.d_offset if ev is not None else P.n_p
    d_hi = d_lo + (ev.n_d if ev is not None else 0)
    computed = [v for v in variables if v.vr >= P.n_p]
    state_vr = {v.state: v.vr for v in computed if v.state >= 0}
    nx, nf = P.n_x, len(init.fixed_items)
    wm, tm = ca.MX.sym("w", init.n), ca.MX.sym("t")
    pm, fm, sm = ca.MX.sym("p", P.n_p), ca.MX.sym("f", nf), ca.MX.sym("s", nx)
    w = init.newton(wm, tm, pm, fm, sm)
    p_set = set(P.p_names)
    exprs = [e for n, e in P.outputs.items() if n not in p_set]
    out = ca.Function("acfmu_dep_init", [P.t, P.x, P.z, P.p], [ca.vertcat(*exprs)])(
        tm, w[:nx], w[nx:], pm)
    # the columns (p, fixed values, start values) as value references (-1: not a known)
    known = [k if not d_lo <= k < d_hi else -1 for k in range(P.n_p)]
    for name, _ in init.fixed_items:
        where = P.symbol_of(name)
        known.append(state_vr[where[1]] if where is not None and where[0] == "x" else -1)
    assumed = set(init.assumed)
    known += [state_vr[i] if i in assumed else -1 for i in range(nx)]
    sp = ca.jacobian_sparsity(out, ca.vertcat(pm, fm, sm))
    deps: dict[int, set[int]] = {v.vr: set() for v in computed}
    for r, c in zip(*sp.get_triplet()):
        if known[c] >= 0:
            deps[P.n_p + r].add(known[c])
    return {vr: sorted(d) for vr, d in deps.items()}


def _model_header(P: DAEProblem, variables: list[FmuVariable], init: _InitSystem,
                  use_newton: bool, x0: np.ndarray, z0: np.ndarray, guid: str,
                  kinds: tuple[str, ...]) -> str:
    fixed_state = [-1] * P.n_x
    for k, (name, _) in enumerate(init.fixed_items):
        where = P.symbol_of(name)
        if where is not None and where[0] == "x":
            fixed_state[where[1]] = k
    computed = [v for v in variables if v.vr >= P.n_p]
    lines = [
        "/* Generated by acausal.fmi.export_fmu: sizes, start values and tables of "
        f"{P.name}. */\n",
        "#ifndef ACFMU_MODEL_H\n#define ACFMU_MODEL_H\n#include <math.h>\n",
        f"#define ACFMU_MODEL_NAME {_c_string(P.name)}\n",
        f"#define ACFMU_GUID {_c_string(guid)}\n",
        f"#define ACFMU_NX {P.n_x}\n#define ACFMU_NZ {P.n_z}\n#define ACFMU_NP {P.n_p}\n",
        f"#define ACFMU_NOUT {len(computed)}\n#define ACFMU_NFIX {len(init.fixed_items)}\n",
        f"#define ACFMU_INIT_NEWTON {int(use_newton)}\n",
        f"#define ACFMU_PROVIDES_ME {int('me' in kinds)}\n",
        f"#define ACFMU_PROVIDES_CS {int('cs' in kinds)}\n",
        _c_array("ACFMU_X0", "double", x0),
        _c_array("ACFMU_XSTART", "double", P.x_start),
        _c_array("ACFMU_XNOMINAL", "double", P.x_nominal),
        _c_array("ACFMU_Z0", "double", z0),
        _c_array("ACFMU_P0", "double", P.p_values),
        _c_array("ACFMU_VFIX0", "double", [v for _, v in init.fixed_items]),
        _c_array("ACFMU_FIX_OF_STATE", "int", fixed_state),
        _c_array("ACFMU_OUT_STATE", "int", [v.state for v in computed]),
        _c_array("ACFMU_NAMES", "str", P.p_names + [v.name for v in computed]),
        *_event_header(P),
        "#endif\n",
    ]
    return "".join(lines)


def _c_compiler() -> str:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise FMUExportError(f"FMU export needs a C compiler to build the binary; {cc!r} was "
                             "not found on PATH (install gcc or set $CC)")
    return cc


_NOT_IN_THE_LOOP = frozenset({"acfmu_init_res.c", "acfmu_init_jac.c", "acfmu_alg_fwd.c",
                              "acfmu_out_fwd.c"})
"""The generated files no integrator evaluates during the integration: the initialization
(once per ``fmi2ExitInitializationMode``) and the directional derivatives (on request). A
long one is compiled with the derivative flags of :func:`acausal.solvers.c_build.
unit_flags`. The Co-Simulation Jacobians ``acfmu_jac`` are not among them: RODAS4
evaluates them at every step, and at ``-O0`` (measured, the oscillation case with 10 cells
per pipe, GCC 12) they save 14 s of compiler CPU (8.6 s instead of 22.6) but cost every
10-s Co-Simulation run 11 % (17.8 s of CPU instead of 16.0)."""


def _compile(cc: str, sources: Path, obj_dir: Path, lib: Path, files: list[str],
             link_flags: tuple[str, ...] = (), unused: frozenset[str] = frozenset()) -> None:
    """Compile each file to an object (as many at once as there are cores, the longest
    first), then link.

    The flags are those of acausal's own C builds (:func:`acausal.solvers.c_build.
    compiler_flags` and :func:`~acausal.solvers.c_build.unit_flags`): ``-O1`` for the
    wrapper and the functions evaluated at every right-hand side (the ODE, the torn blocks'
    residual and Jacobian, every variable, the events), ``-O0`` for the long files of
    :data:`_NOT_IN_THE_LOOP`, and for the `unused` files whatever their length (those the
    FMU never calls: ``acfmu_jac``, all zeros, in a Model Exchange FMU; GCC's ``-O1`` is
    pathologically slow on its dense zero stores: 9.4 s instead of 0.8 on the control-design
    Plant, and the ME build of the oscillation case with 10 cells per pipe took 558 s of
    compiler CPU with every file at ``-O1``, 18.7 s now).
    ``$ACAUSAL_FMU_CFLAGS`` and ``$ACAUSAL_FMU_CFLAGS_DERIVATIVES`` replace them."""
    _, flags, deriv = compiler_flags("ACAUSAL_FMU")
    jobs = max(1, os.cpu_count() or 1)
    size = {f: (sources / f).stat().st_size for f in files}
    pending = sorted(files, key=lambda f: -size[f])  # the longest first: shortest wall time
    objects = [str(obj_dir / (Path(f).stem + ".o")) for f in files]  # the link's order

    def command(f: str) -> list[str]:
        opts = deriv if f in unused else \
            unit_flags(size[f], f not in _NOT_IN_THE_LOOP, flags, deriv)
        return [cc, *opts, "-c", "-fPIC", "-fvisibility=hidden", "-I", str(sources),
                str(sources / f), "-o", str(obj_dir / (Path(f).stem + ".o"))]

    def run(cmd: list[str]) -> tuple[list[str], subprocess.CompletedProcess]:
        return cmd, subprocess.run(cmd, capture_output=True, text=True)

    # a pool, not a queue in order: a core that finishes a short file takes the next one
    with ThreadPoolExecutor(max_workers=max(1, min(jobs, len(files)))) as pool:
        futures = [pool.submit(run, command(f)) for f in pending]
        for future in as_completed(futures):
            cmd, proc = future.result()
            if proc.returncode != 0:
                for other in futures:
                    other.cancel()
                raise FMUExportError(f"compiling the FMU's C code failed:\n{' '.join(cmd)}"
                                     f"\n{proc.stderr[-4000:]}")
    cmd = [cc, "-shared", *objects, *link_flags, "-o", str(lib), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FMUExportError(f"linking the FMU's binary failed:\n{' '.join(cmd)}\n"
                             f"{proc.stderr[-4000:]}")


def _fmi3_export_only(folder: Path) -> tuple[str, ...]:
    """Linker flags that export only the fmi3 functions of an FMI 3.0 binary (GNU ld's
    version script; the core's fmi2 entry points stay internal). Elsewhere none: the fmi2
    functions are then exported too, which an FMI 3.0 importer never looks up."""
    if not sys.platform.startswith("linux"):
        return ()
    script = folder / "fmi3.map"
    script.write_text("{ global: fmi3*; local: *; };\n")
    return (f"-Wl,--version-script={script}",)


def export_fmu(model: Any, path: str | Path, kind: str = "me", fmi_version: str = "2.0", *,
               stop_time: float | None = None, tolerance: float = 1e-6) -> Path:
    """Export a compiled model (or a :class:`~acausal.problem.DAEProblem`) as an FMU.

    Parameters
    ----------
    model : CompiledModel or DAEProblem
        A continuous or hybrid model (events: event indicators in Model Exchange, events
        handled inside Co-Simulation); not one with dynamic state selection.
    path : str or Path
        The ``.fmu`` file to write (folders are created).
    kind : {"me", "cs", "both"}
        FMI 2.0 Model Exchange, Co-Simulation (internal solver RODAS4, an L-stable
        Rosenbrock method of order 4 with exact Jacobians, see ``acfmu_cs.c``), or one FMU
        that provides both. FMI 3.0: ``"me"`` only.
    fmi_version : {"2.0", "3.0"}
        FMI 2.0, or FMI 3.0 Model Exchange (the fmi3 functions of ``fmu3.c``, a thin layer
        over the same core; ``modelDescription.xml`` in the 3.0 format, see
        :mod:`acausal.fmi.model_description3`).
    stop_time : float, optional
        ``DefaultExperiment/stopTime``.
    tolerance : float
        ``DefaultExperiment/tolerance`` (the CS solver's rtol unless the importer sets one).

    Returns
    -------
    Path
        The written FMU.

    Raises
    ------
    FMUExportError
        A model with dynamic state selection (not supported yet), no C compiler, or a
        failed build (the compiler's message included).
    OptionError
        An unknown `kind` or `fmi_version`, or FMI 3.0 with Co-Simulation (not supported
        yet).
    MissingDependencyError
        FMPy (the ``fmi`` extra, source of the FMI headers) is not installed.
    """
    version = _fmi_version(fmi_version)
    if kind not in _KINDS:
        raise OptionError(f"kind={kind!r}: use 'me' (Model Exchange), 'cs' (Co-Simulation) "
                          "or 'both'")
    if version == "3.0" and kind != "me":
        raise OptionError(f"kind={kind!r} with fmi_version='3.0': FMI 3.0 Co-Simulation is "
                          "not supported yet; export FMI 3.0 Model Exchange (kind='me') or "
                          "FMI 2.0 Co-Simulation (fmi_version='2.0')")
    P, compiled = _problem_of(model)
    if P.state_sets is not None:
        raise FMUExportError(f"{P.name} uses dynamic state selection: FMU export of such "
                             "models is not supported yet")
    headers = fmi_headers(version)
    cc = _c_compiler()
    plat, suffix = _platform() if version == "2.0" else _platform3()
    kinds = _KINDS[kind]
    x0, z0 = initialize(P, warn_assumed=False)
    init = _InitSystem(P, False)
    use_newton = bool(init.square and not init.over_eqs and not init.undetermined)
    exact = set(init.assumed) | {P.symbol_of(n)[1] for n, _ in init.fixed_items
                                 if (P.symbol_of(n) or ("", -1))[0] == "x"}
    variables = fmu_variables(P, x0, exact, _top_outputs(compiled))
    ident = _identifier(P.name)
    tag = kind if version == "2.0" else kind + "fmi3"
    digest = hashlib.sha256((P.uid + tag + ca.__version__).encode()).hexdigest()
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    functions = _functions(P, init, with_jac="cs" in kinds)
    sources = ["fmu.c", "acfmu_cs.c", "acfmu_events.c", "acfmu_state.c",
               *[f"{f.name()}.c" for f in functions]]
    deps = _dependencies(P, variables)
    init_deps = _initial_dependencies(P, init, variables) if use_newton else None
    link_flags: tuple[str, ...] = ()
    if version == "2.0":
        xml = model_description_xml(P, variables, model_identifier=ident, guid=guid,
                                    kinds=kinds, source_files=sources, tolerance=tolerance,
                                    stop_time=stop_time, dependencies=deps,
                                    initial_dependencies=init_deps)
    else:
        sources.insert(1, "fmu3.c")
        xml = model_description3_xml(P, variables, model_identifier=ident, token=guid,
                                     tolerance=tolerance, stop_time=stop_time,
                                     dependencies=deps, initial_dependencies=init_deps)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="acausal_fmu_") as tmp:
        root, obj_dir = Path(tmp) / "fmu", Path(tmp) / "obj"
        src = root / "sources"
        src.mkdir(parents=True)
        obj_dir.mkdir()
        for f in functions:  # one file each: they compile in parallel
            gen = ca.CodeGenerator(f"{f.name()}.c", {"with_header": True,
                                                     "with_export": False})
            gen.add(f)
            gen.generate(str(src) + os.sep)
        (src / "acfmu_functions.h").write_text(
            "/* The CasADi-generated functions of the model (one file each). */\n"
            + "".join(f'#include "{f.name()}.h"\n' for f in functions))
        shutil.copy(_HERE / "fmu_template.c", src / "fmu.c")
        for name in _TEMPLATE_FILES[1:]:
            shutil.copy(_HERE / name, src / name)
        for h in _HEADERS + (_HEADERS3 if version == "3.0" else ()):
            shutil.copy(headers / h, src / h)  # the standard headers may be distributed
        if version == "3.0":
            shutil.copy(_HERE / "fmu3.c", src / "fmu3.c")
            (src / "buildDescription.xml").write_bytes(build_description_xml(ident, sources))
            link_flags = _fmi3_export_only(Path(tmp))
        (src / "acfmu_model.h").write_text(_model_header(P, variables, init, use_newton,
                                                         x0, z0, guid, kinds))
        (root / "modelDescription.xml").write_bytes(xml)
        bindir = root / "binaries" / plat
        bindir.mkdir(parents=True)
        _compile(cc, src, obj_dir, bindir / f"{ident}{suffix}", sources, link_flags,
                 unused=frozenset() if "cs" in kinds else frozenset({"acfmu_jac.c"}))
        tmp_fmu = path.with_name(path.name + ".part")
        with zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    zf.write(file, file.relative_to(root).as_posix())
        os.replace(tmp_fmu, path)
    return path
