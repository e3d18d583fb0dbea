"""Components: the base classes a model is written with, and arrays of them.

:class:`Model` and :class:`Connector` (both :class:`Component`) are written as Python classes
whose class attributes are declarations (:mod:`acausal.lang.declarations`), connectors and
sub-components. Calling a class (``Resistor(R=10)``) creates a *template*: it only records the
modifications. Elaboration (:func:`acausal.compiler.frontend.elaborate.elaborate`) turns a
template into an *elaborated instance*, with one CasADi symbol per scalar member, its dotted
path and its place in the instance tree. The language defines both kinds of object; it does
not elaborate.

An elaborated instance carries (set by elaboration, read by the operators and the compiler):
``_elaborated`` (True), ``_path`` (dotted path, ``""`` for the top), ``_parent``,
``_children`` (sub-components and connectors, in declaration order), ``_own_vars`` (names of
its own variables) and, for connectors, ``_conn_members`` (per member: its declaration and
symbols).
"""

from __future__ import annotations

import ast
import inspect
from collections.abc import Iterable, Iterator
from functools import lru_cache
from typing import Any

import casadi as ca

from acausal.errors import ModelDefinitionError, UnknownNameError
from acausal.lang.declarations import ArrayDecl, Declaration, _caller_source, _order


def _collect_declarations(cls: type) -> dict[str, Any]:
    """The declarations of ``cls`` and its bases by name, a subclass overriding its bases
    (a plain attribute of the same name removes an inherited declaration)."""
    decls: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        for name, value in vars(klass).items():
            if name.startswith("_"):
                continue
            if isinstance(value, (Declaration, ArrayDecl, Component)):
                decls.pop(name, None)
                decls[name] = value
            elif name in decls:
                decls.pop(name)  # overridden by a plain attribute
    return decls


def _reject_classes_as_members(cls: type) -> None:
    """Raise if a class attribute of ``cls`` is a component *class* (``r = Resistor``).

    A class attribute must be an instance (a template, ``Resistor()``) to declare a
    sub-component; the bare class is silently no declaration, and ``self.r.p`` later reaches
    the class's unelaborated template (the puzzling "Pin() is not a connector"). A class
    defined inside the body (a nested class) is not a mistake and is left alone.
    """
    for name, value in vars(cls).items():
        if name.startswith("_") or not (isinstance(value, type) and issubclass(value, Component)):
            continue
        if value.__qualname__ == f"{cls.__qualname__}.{name}":
            continue  # a nested class definition
        where = cls._class_source
        try:
            lines, start = inspect.getsourcelines(cls)
            for k, line in enumerate(lines):
                if line.lstrip().startswith(f"{name} ") or line.lstrip().startswith(f"{name}="):
                    where = f"{inspect.getsourcefile(cls)}:{start + k}"
                    break
        except (OSError, TypeError):
            pass
        raise ModelDefinitionError(
            f"{cls.__name__}.{name}{' at ' + where if where else ''}: {name} = "
            f"{value.__name__} is the class; write {value.__name__}() to declare a component "
            "(a class attribute declares a sub-component only as an instance)")


@lru_cache(maxsize=512)
def _class_lines(path: str) -> dict[str, list[int]]:
    """Qualified name -> line numbers of the ``class`` statements of a source file, from one
    parse of the file (``inspect.getsourcelines`` parses the whole file again for every
    class: 4.5 s of importing the library)."""
    try:
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError):
        return {}
    out: dict[str, list[int]] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                name = prefix + child.name
                first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                out.setdefault(name, []).append(first)
                visit(child, name + ".")
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                visit(child, f"{prefix}{child.name}.<locals>.")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def _find_class_source(cls: type) -> str:
    """``"file.py:line"`` of the class statement of ``cls`` (``""`` when it has no file)."""
    try:
        path = inspect.getsourcefile(cls)
    except (OSError, TypeError):
        return ""
    if not path:
        return ""
    lines = _class_lines(path).get(cls.__qualname__, [])
    if len(lines) == 1:
        return f"{path}:{lines[0]}"
    try:  # two classes of one name in one scope: let inspect decide
        return f"{path}:{inspect.getsourcelines(cls)[1]}"
    except (OSError, TypeError):
        return ""


class _ClassSource:
    """``cls._class_source``: where the class statement is, found on first use (most classes
    of a library never need it) and kept on that class."""

    def __get__(self, obj: object, owner: type) -> str:
        value = owner.__dict__.get("_class_source_value")
        if value is None:
            value = _find_class_source(owner)
            type.__setattr__(owner, "_class_source_value", value)
        return value


class Component:
    """Common base of :class:`Connector` and :class:`Model`: declarations, modifications
    and the user hooks ``setup()``/``declare()``; elaborated by the compiler."""

    _partial = False
    _class_source = _ClassSource()

    def __init_subclass__(cls, partial: bool = False, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        cls._partial = partial
        cls._declarations = _collect_declarations(cls)
        _reject_classes_as_members(cls)

    def __init__(self, **modifications: Any) -> None:
        self._modifications = dict(modifications)
        self._elaborated = False
        self._order = next(_order)
        self._source = _caller_source(2)
        self._path = ""

    def __class_getitem__(cls, size: int | str) -> ArrayDecl:
        return ArrayDecl(cls(), size)

    def __set_name__(self, owner: type, name: str) -> None:
        self._decl_name = name

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)  # private names: cheap, no suggestions
        path = self.__dict__.get("_path", "")
        known = list(type(self)._declarations) + [
            k for k in self.__dict__ if not k.startswith("_")]
        where = path or type(self).__name__
        raise UnknownNameError(
            f"{type(self).__name__} {where!r} has no member {name!r}",
            path=f"{path}.{name}" if path else name, name=name, candidates=known)

    def __repr__(self) -> str:
        if self._elaborated:
            return f"<{type(self).__name__} {self._path}>"
        mods = ", ".join(f"{k}={v!r}" for k, v in self._modifications.items())
        return f"{type(self).__name__}({mods})"

    def setup(self) -> None:
        """Hook run after structural parameters are set: add declarations with ``declare``."""

    def declare(self, name: str, decl: Any) -> None:
        """Add a declaration from ``setup()`` (for sizes known only at instantiation)."""
        if name in type(self)._declarations or name in self.__dict__.get("_extra_decls", {}):
            raise ModelDefinitionError(f"{self._qual(name)}: duplicate declaration")
        if isinstance(decl, type) and issubclass(decl, Component):
            raise ModelDefinitionError(
                f"{self._qual(name)}: declare({name!r}, {decl.__name__}) at {_caller_source(2)}: "
                f"{decl.__name__} is the class; write {decl.__name__}() to declare a component")
        if isinstance(decl, (Declaration, ArrayDecl)):
            decl.name = name
        self.__dict__.setdefault("_extra_decls", {})[name] = decl

    def _qual(self, name: str) -> str:
        return f"{self._path}.{name}" if self._path else name


class ComponentArray:
    """An elaborated array of connectors or components (``ports[0]``, ``len(ports)``)."""

    def __init__(self, path: str, items: list[Component]) -> None:
        self._path = path
        self._items = items

    def __getitem__(self, i: int) -> Component:
        try:
            return self._items[i]
        except IndexError:
            raise UnknownNameError(f"{self._path}[{i}]: index out of range (size "
                                   f"{len(self._items)})", path=f"{self._path}[{i}]") from None

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[Component]:
        return iter(self._items)

    def __repr__(self) -> str:
        return f"<array {self._path} of {len(self._items)}>"


class Connector(Component):
    """Base class of connectors: declare ``Potential``, ``Flow`` and ``Stream`` members."""

    def _signature(self) -> tuple:
        return tuple((n, m["decl"].kind if m["decl"].kind not in ("input", "output") else "signal",
                      m["decl"].shape) for n, m in self._conn_members.items())

    def _describe(self) -> str:
        return ", ".join(f"{k} {n}" for n, k, _ in self._signature())

    def _flow_symbols(self) -> list[ca.SX]:
        return [s for m in self._conn_members.values() if m["decl"].kind == "flow"
                for s in m["symbols"]]

    def _members(self, kind: str) -> list[tuple[str, list[ca.SX]]]:
        return [(n, m["symbols"]) for n, m in self._conn_members.items()
                if m["decl"].kind == kind]


class Model(Component):
    """Base class of models: declare parameters, variables, connectors and components.

    Subclasses write ``equations(self)`` returning or yielding ``lhs == rhs`` equations and
    ``connect(a, b)`` statements. A class declared ``class X(Model, partial=True)`` is partial:
    it can be extended but not compiled.
    """

    def equations(self) -> Iterable[Any]:
        """The equations of this component (none by default)."""
        return []

    def initial_equations(self) -> Iterable[Any]:
        """Equations that hold at the start time only (none by default)."""
        return []


def partial(cls: type) -> type:
    """Class decorator marking a model as partial (equivalent to ``partial=True``)."""
    cls._partial = True
    return cls
