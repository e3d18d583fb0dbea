"""The ``acausal`` command line: ``acausal stats`` and ``acausal simulate``.

Both keep the compiled model in the cache directory (:func:`acausal.cache.cache_dir`, under
``models/``), keyed by a hash of what it is compiled from: the model (the path of its
module's file and the class), the parameter overrides, the compile options, the acausal
version and the source of the acausal package, Python's and CasADi's versions. The entry also
lists every project file that loading and compiling the model imported (the model's file
among them; modules outside the interpreter's prefix and site-packages) with the hash of its
content; an entry whose files changed is compiled again and replaced.
So a second ``acausal simulate`` of an unchanged model starts without recompiling;
``--no-cache`` compiles and stores nothing, ``--verbose`` says which happened.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import importlib
import importlib.util
import json
import os
import re
import site
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from acausal.errors import (
    AcausalError,
    OptionError,
    ParameterError,
    UnknownNameError,
    optional_import,
)
from acausal.lang.components import Component, ComponentArray
from acausal.lang.declarations import ArrayDecl, Parameter, StructuralParameter, Variable


def load_model(spec: str) -> Any:
    """Resolve ``MODULE:CLASS`` where MODULE is a dotted module name or a ``.py`` path."""
    if ":" not in spec:
        raise UnknownNameError(f"model {spec!r}: expected MODULE:CLASS "
                               "(e.g. examples/oscillation_test_case.py:OscillationTestCase)",
                               name=spec)
    mod_name, _, cls_name = spec.rpartition(":")
    if mod_name.endswith(".py") or "/" in mod_name:
        path = Path(mod_name)
        if not path.exists():
            raise UnknownNameError(f"model file {mod_name!r} does not exist", name=mod_name)
        sys.path.insert(0, str(path.resolve().parent))
        mspec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(mspec)
        sys.modules[path.stem] = module
        mspec.loader.exec_module(module)
    else:
        try:
            module = importlib.import_module(mod_name)
        except ModuleNotFoundError as exc:
            raise UnknownNameError(f"module {mod_name!r} not found", name=mod_name) from exc
    try:
        return getattr(module, cls_name)
    except AttributeError:
        raise UnknownNameError(f"module {mod_name!r} has no class {cls_name!r}", name=cls_name,
                               candidates=[n for n in dir(module) if not n.startswith("_")]
                               ) from None


_TRUE = ("true", "1", "yes", "on")
_FALSE = ("false", "0", "no", "off")


def parse_params(items: list[str] | None, model: Any = None) -> dict[str, Any]:
    """``["a.b=1.5", "n=10", ...]`` -> ``{"a.b": 1.5, "n": 10}``: each value parsed by the
    type its path is declared with in ``model`` (see :func:`declaration`).

    A structural parameter declared ``type=int``, ``float``, ``bool`` or ``str`` gets a value
    of that type (``n=10`` is the int 10, ``fast=true`` is True); a parameter, a start value
    or anything else a number, or a list of numbers written ``[1, 2]``; an untyped structural
    parameter a Python literal. A path through a component declared in ``setup()`` is looked
    up in the model's instance tree (built with the other overrides; a literal if it cannot
    be built). The parsed values are compile()'s dotted-path overrides, so
    that the command line follows its rules (``masses.m`` modifies every element of the array
    ``masses``) and its errors for a path that does not exist.
    """
    split = []
    for item in items or []:
        if "=" not in item:
            raise UnknownNameError(f"--param {item!r}: expected PATH=VALUE", name=item)
        k, _, v = item.partition("=")
        split.append((item, k.strip(), v.strip()))
    decls = {path: declaration(model, path) for _, path, _ in split}
    out: dict[str, Any] = {}
    tree: Any = None
    for item, path, text in split:
        if decls[path] is not None or model is None:
            out[path] = _parse_value(item, path, text, decls[path])
    for item, path, text in split:
        if path not in out:  # through a component declared in setup(): ask the instances
            if tree is None:
                tree = _instances(model, out)
            out[path] = _parse_value(item, path, text, _instance_declaration(tree, path))
    return {path: out[path] for _, path, _ in split}


def declaration(model: Any, path: str) -> Any:
    """The declaration a dotted override path names in ``model``'s classes, or None.

    Followed through the declarations of the class bodies (components, arrays of components
    with or without an index, a component redeclared by a template's modification) down to
    the last name; ``x.start`` and the other attributes of a variable give the variable's
    attribute name as a string. None where the path leaves the class bodies (a component
    declared in ``setup()``, looked up in the instances then) or names nothing (the value is
    then parsed as a literal and compile() judges the path).
    """
    if model is None:
        return None
    cls = model if isinstance(model, type) else type(model)
    mods: dict[str, Any] = {} if isinstance(model, type) else model._modifications
    names = path.split(".")
    for i, seg in enumerate(names):
        name = seg.partition("[")[0]
        redeclared = mods.get(name)
        d = redeclared if isinstance(redeclared, Component) else (
            getattr(cls, "_declarations", {}).get(name))
        if i == len(names) - 1:
            return d
        if isinstance(d, Variable):
            return names[i + 1] if i + 2 == len(names) else None
        if isinstance(d, ArrayDecl):
            d = d.template
        if not isinstance(d, Component):
            return None
        cls, mods = type(d), d._modifications
    return None


def _instances(model: Any, overrides: dict[str, Any]) -> Any:
    """The instance tree of ``model`` with ``overrides`` (components declared in
    ``setup()`` exist only there), or False if it cannot be built (compile() will say why)."""
    from acausal.compiler.frontend.elaborate import instantiate

    try:
        return instantiate(model, overrides)[0]
    except AcausalError:
        return False


def _instance_declaration(inst: Any, path: str) -> Any:
    """:func:`declaration` of ``path`` looked up in the instance tree ``inst``."""
    names = path.split(".")
    for i, seg in enumerate(names):
        if not isinstance(inst, Component):
            return None
        name, _, index = seg.partition("[")
        d = {**type(inst)._declarations, **inst.__dict__.get("_extra_decls", {})}.get(name)
        if i == len(names) - 1:
            return d
        if isinstance(d, Variable):
            return names[i + 1] if i + 2 == len(names) else None
        inst = inst.__dict__.get(name)
        if isinstance(inst, ComponentArray):
            try:
                inst = inst[int(index.rstrip("]") or 0)]
            except (ValueError, UnknownNameError):
                return None
    return None


def _parse_value(item: str, path: str, text: str, decl: Any) -> Any:
    """The value ``text`` of ``--param item`` for the declaration ``decl`` of ``path``."""
    if isinstance(decl, StructuralParameter) and decl.type in (int, float, bool, str):
        kind = decl.type.__name__
        if decl.type is str:
            return text
        if decl.type is bool:
            if text.lower() in _TRUE + _FALSE:
                return text.lower() in _TRUE
            expected = "true or false (or 1/0, yes/no, on/off)"
        else:
            try:
                return decl.type(text)
            except ValueError:
                expected = "an integer" if decl.type is int else "a number"
        raise ParameterError(f"--param {item!r}: {path} is a{'n' if kind == 'int' else ''} "
                             f"{kind} structural parameter, got {text!r}; expected "
                             f"{expected}", path=path, value=text)
    if isinstance(decl, StructuralParameter) or decl is None:
        try:
            return ast.literal_eval(text)
        except (ValueError, SyntaxError):
            return text
    if isinstance(decl, str) and decl == "fixed":  # a variable's attribute
        if text.lower() in _TRUE + _FALSE:
            return text.lower() in _TRUE
        raise ParameterError(f"--param {item!r}: {text!r} is not true or false", path=path,
                             value=text)
    if isinstance(decl, Parameter) and re.match(r"\s*[-+]?(\d|\.\d).*[A-Za-z%]", text):
        return text  # a value with a unit ("2 bar"): compile() converts it to the declared one
    return _number(item, path, text)


def _number(item: str, path: str, text: str) -> float | list:
    """A number, or a (nested) list of numbers written as a Python literal."""
    try:
        return float(text)
    except ValueError:
        pass
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        value = None
    if isinstance(value, (list, tuple)) and value:
        try:
            np.asarray(value, dtype=float)
            return list(value)
        except (TypeError, ValueError):
            pass
    raise ParameterError(f"--param {item!r}: {text!r} is not a number", path=path)


def _solver_options(args: argparse.Namespace) -> dict[str, float]:
    """``--rtol``, ``--atol`` and ``--start-time`` as keyword arguments of ``simulate()``
    (those given only: the defaults are simulate()'s). Parsed here rather than by argparse
    so that a bad value is the command's one-line OptionError naming the option, not a usage
    message."""
    from acausal.solvers.simulation.driver import check_number  # simulate()'s own check

    out: dict[str, float] = {}
    for name, positive in (("rtol", True), ("atol", True), ("start_time", False)):
        text = getattr(args, name)
        if text is None:
            continue
        flag = "--" + name.replace("_", "-")
        try:
            value = float(text)
        except ValueError:
            raise OptionError(f"{flag} {text!r}: not a number") from None
        out[name] = check_number(flag, value, positive=positive)
    return out


# -- the cache of compiled models ------------------------------------------------------------

_CACHE_FORMAT = "acausal-cli-model-cache 1"
_PACKAGE_DIR = Path(__file__).resolve().parent


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _file_digest(path: str | Path) -> str | None:
    """The hash of a file's content, None if it cannot be read (deleted, moved)."""
    try:
        return _digest(Path(path).read_bytes())
    except OSError:
        return None


def _package_digest() -> str:
    """The acausal version and the hash of every source file of the package: a changed
    compiler (an editable install between releases) is another key."""
    from acausal import __version__

    h = hashlib.sha256(__version__.encode())
    for path in sorted(_PACKAGE_DIR.rglob("*.py")):
        h.update(path.relative_to(_PACKAGE_DIR).as_posix().encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def _outside_project() -> tuple[str, ...]:
    """Directories whose modules are no project files: the interpreter's prefixes, the
    site-packages directories and the acausal package (which the key hashes as a whole)."""
    dirs = {sys.prefix, sys.base_prefix, sys.exec_prefix, *site.getsitepackages(),
            site.getusersitepackages(), str(_PACKAGE_DIR)}
    return tuple(str(Path(d).resolve()) + os.sep for d in dirs if d)


def project_files() -> dict[str, str]:
    """Every project source file among the imported modules, by absolute path, with the hash
    of its content: what the cache entry of a model depends on besides the key."""
    outside = _outside_project()
    files: dict[str, str] = {}
    for module in list(sys.modules.values()):
        name = getattr(module, "__file__", None)
        if not name or not name.endswith(".py"):
            continue
        path = str(Path(name).resolve())
        if path.startswith(outside) or path in files:
            continue
        digest = _file_digest(path)
        if digest is not None:
            files[path] = digest
    return files


def model_key(spec: str, model: Any, overrides: dict[str, Any], options: Any = None) -> str:
    """The cache key of ``model`` (the class or instance ``spec`` names) compiled with
    ``overrides`` and ``options``: see the module notes for what goes into it. The content
    of the model's file is not in the key but in the entry's list of files, so that an edit
    replaces the entry of the model instead of adding one."""
    cls = model if isinstance(model, type) else type(model)
    module = sys.modules.get(cls.__module__)
    source = getattr(module, "__file__", None)
    parts = [_CACHE_FORMAT, _package_digest(), sys.version, _casadi_version(),
             f"{cls.__module__}:{cls.__qualname__}",
             str(Path(source).resolve()) if source else spec,
             repr(None if isinstance(model, type) else model._modifications),
             repr(sorted(overrides.items())), repr(options)]
    return _digest("\n".join(parts).encode())[:32]


def _casadi_version() -> str:
    import casadi

    return casadi.__version__


def _models_dir() -> Path:
    from acausal.cache import cache_dir

    path = cache_dir() / "models"
    path.mkdir(parents=True, exist_ok=True)
    return path


def load_cached(key: str) -> Any:
    """The compiled model stored under ``key``, or None: no entry, a project file it was
    compiled from changed, or the entry cannot be read (then it is compiled again)."""
    from acausal.compiled import CompiledModel

    entry = _models_dir() / f"{key}.json"
    try:
        meta = json.loads(entry.read_text())
        if meta.get("format") != _CACHE_FORMAT:
            return None
        if any(_file_digest(path) != digest for path, digest in meta["files"].items()):
            return None
        return CompiledModel.load(entry.parent / meta["model"])
    except (OSError, ValueError, KeyError, TypeError, AcausalError):
        return None


def store_cached(key: str, compiled: Any) -> Path:
    """Store ``compiled`` under ``key`` with the project files it depends on (the model file
    first, then its index, each replaced atomically, so a concurrent reader sees the old
    entry or the new one). Returns the model file."""
    directory = _models_dir()
    files = project_files()
    name = f"{key}-{_digest(json.dumps(files, sort_keys=True).encode())[:12]}.pkl"
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp_", suffix=".pkl")
    os.close(fd)
    try:
        compiled.save(tmp)
        os.replace(tmp, directory / name)
        entry = directory / f"{key}.json"
        previous = None
        if entry.exists():
            try:
                previous = json.loads(entry.read_text()).get("model")
            except (OSError, ValueError):
                previous = None
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp_", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump({"format": _CACHE_FORMAT, "model": name, "files": files}, f, indent=1)
        os.replace(tmp, entry)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    if previous and previous != name:  # the entry of the files as they were before
        (directory / previous).unlink(missing_ok=True)
    return directory / name


def compile_cached(args: argparse.Namespace, model: Any, overrides: dict[str, Any]
                   ) -> tuple[Any, str]:
    """The compiled model, from the cache when its entry is current (``--no-cache``: always
    compiled, nothing stored), and one line saying which (for ``--verbose``)."""
    from acausal.compiled import compile

    key = None
    if not args.no_cache:
        t0 = time.perf_counter()
        key = model_key(args.model, model, overrides)
        m = load_cached(key)
        if m is not None:
            return m, (f"model: loaded from the cache in {time.perf_counter() - t0:.2f} s "
                       f"(key {key[:12]})")
    t0 = time.perf_counter()
    m = compile(model, overrides)
    seconds = time.perf_counter() - t0
    if key is None:
        return m, f"model: compiled in {seconds:.2f} s (cache off)"
    try:
        where = store_cached(key, m)
    except OSError as exc:  # a full disk or a read-only cache: simulate all the same
        return m, f"model: compiled in {seconds:.2f} s (not cached: {exc})"
    return m, f"model: compiled in {seconds:.2f} s, cached as {where}"


def _say(args: argparse.Namespace, line: str) -> None:
    if args.verbose:
        print(line, file=sys.stderr)


def _cmd_stats(args: argparse.Namespace) -> int:
    from acausal.compiled import compile

    model = load_model(args.model)
    overrides = parse_params(args.param, model)
    if args.component:  # a subtree's figures need the structural analysis: compile
        m = compile(model, overrides)
    else:  # the whole model's statistics and report are kept in the cache
        m, how = compile_cached(args, model, overrides)
        _say(args, how)
    st = m.statistics.for_component(args.component) if args.component else m.statistics
    print(st)
    if args.report:
        print()
        print(m.report(args.component or ""))
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    options = _solver_options(args)
    model = load_model(args.model)
    # the parameters are compile()'s overrides: one path for their rules and errors
    m, how = compile_cached(args, model, parse_params(args.param, model))
    _say(args, how)
    if args.codegen:
        options["codegen"] = True
    if args.inputs:  # input time series: time, then one column per input
        from acausal.solvers.simulation.inputs import read_inputs_csv

        options.update(inputs=read_inputs_csv(args.inputs),
                       input_interpolation=args.input_interpolation)
    res = m.simulate(args.stop_time, solver=args.solver, n_points=args.n_points,
                     progress=args.progress, **options)
    names = args.var or m.states
    for n in names:
        res[n]  # an unknown name fails (with suggestions) before any file is written
    if args.csv:
        res.to_pandas(args.var).to_csv(args.csv)  # every variable without --var
        print(f"wrote {args.csv}")
    if args.plot:
        matplotlib = optional_import("matplotlib", "plot", "acausal simulate --plot")
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        res.plot(names)
        fig = plt.gcf()
        fig.savefig(args.plot, dpi=120)
        plt.close(fig)
        print(f"wrote {args.plot}")
    for n in names:
        print(f"{n}(t={res.time[-1]:g}) = {res[n][-1]:.6g}")
    print(f"solver statistics: {res.stats}")
    if args.codegen:
        from acausal.solvers.c_build import summary

        print(summary())
    return 0


def _cmd_fmu(args: argparse.Namespace) -> int:
    from acausal.compiled import compile

    model = load_model(args.model)
    # compiled afresh: the export reads the flat system (top-level outputs, descriptions),
    # which a model from the cache no longer carries
    m = compile(model, parse_params(args.param, model))
    path = m.export_fmu(args.output, kind=args.kind, fmi_version=args.fmi)
    print(f"wrote {path}")
    return 0


def _cmd_catalogue(args: argparse.Namespace) -> int:
    from acausal.catalogue import write

    current = write(args.out, check=args.check)
    if args.check:
        if not current:
            print(f"{args.out} is stale: run `acausal catalogue` to regenerate it",
                  file=sys.stderr)
            return 1
        print(f"{args.out} is current")
    else:
        print(f"{args.out} {'unchanged' if current else 'written'}")
    return 0


_PARAM_HELP = ("override a parameter, structural parameter or start value by dotted path as "
               "compile() does (a.b sets b in every element of the array a); the value is "
               "parsed by the declared type (repeatable)")


def _cache_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-cache", action="store_true",
                        help="compile the model even if the cache holds it, and store nothing")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="say on stderr whether the model came from the cache")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and docs)."""
    p = argparse.ArgumentParser(prog="acausal", description="acausal modelling language tools")
    sub = p.add_subparsers(dest="command", required=True)
    st = sub.add_parser("stats", help="print causalization statistics of a model")
    st.add_argument("model", help="MODULE:CLASS, MODULE a dotted name or a .py path")
    st.add_argument("--component", default="", help="statistics of this subtree only")
    st.add_argument("--param", action="append", metavar="PATH=VALUE",
                    help=_PARAM_HELP)
    st.add_argument("--report", action="store_true", help="also print the block report")
    _cache_options(st)
    st.set_defaults(func=_cmd_stats)
    si = sub.add_parser("simulate", help="simulate a model")
    si.add_argument("model", help="MODULE:CLASS, MODULE a dotted name or a .py path")
    si.add_argument("--stop-time", type=float, required=True, help="end time [s]")
    si.add_argument("--solver", default="idas",
                    help="idas (default), cvodes, BDF, Radau, LSODA, RK45, DOP853")
    si.add_argument("--param", action="append", metavar="PATH=VALUE",
                    help=_PARAM_HELP)
    si.add_argument("--n-points", type=int, default=500, help="output points (500)")
    si.add_argument("--start-time", help="start time [s] (0)")
    si.add_argument("--rtol", help="relative tolerance of the integrator (1e-6)")
    si.add_argument("--atol", help="absolute tolerance per unit of nominal value (1e-8)")
    si.add_argument("--progress", action="store_true",
                    help="show a progress bar over simulated time")
    si.add_argument("--inputs", metavar="FILE",
                    help="top-level inputs as time series: a CSV file with a header, time in "
                         "the first column, one column per input named by its path")
    si.add_argument("--input-interpolation", default="linear",
                    help="between the samples of --inputs: linear (default), hold, cubic")
    si.add_argument("--csv", metavar="FILE",
                    help="write time and the --var variables (default: every variable) to "
                         "this CSV file")
    si.add_argument("--plot", metavar="FILE", help="plot --var (default: the states) to a PNG")
    si.add_argument("--var", action="append",
                    help="variable to print, write and plot (repeatable; default: the states)")
    si.add_argument("--codegen", action="store_true",
                    help="evaluate the model as compiled C code (built once per machine and "
                         "cached; prints whether it was cached or how long it took)")
    _cache_options(si)
    si.set_defaults(func=_cmd_simulate)
    fm = sub.add_parser("fmu", help="export a model as an FMI 2.0 FMU (docs/fmi.md)")
    fm.add_argument("model", help="MODULE:CLASS or path/to/file.py:CLASS")
    fm.add_argument("-o", "--output", required=True, help="the .fmu file to write")
    fm.add_argument("--kind", choices=["me", "cs", "both"], default="me",
                    help="Model Exchange, Co-Simulation or both (me)")
    fm.add_argument("--fmi", choices=["2", "2.0", "3", "3.0"], default="2.0",
                    help="FMI version: 2.0, or 3.0 (Model Exchange only) (2.0)")
    fm.add_argument("--param", action="append", metavar="PATH=VALUE", help=_PARAM_HELP)
    fm.set_defaults(func=_cmd_fmu)
    # the catalogue's own default (acausal.catalogue.DEFAULT_PATH), written out here: importing
    # the catalogue imports the whole library, seconds that no other command should pay
    default_catalogue = _PACKAGE_DIR.parent / "docs" / "library.md"
    ca = sub.add_parser("catalogue", help="write docs/library.md from the library's classes")
    ca.add_argument("--out", default=str(default_catalogue), help=f"file ({default_catalogue})")
    ca.add_argument("--check", action="store_true",
                    help="only check that the file is current (exit 1 if stale)")
    ca.set_defaults(func=_cmd_catalogue)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``acausal`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except AcausalError as exc:
        print(f"acausal: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
