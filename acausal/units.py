"""Unit strings: parsing them, converting values, printing dimensions.

A unit string is read in the Modelica syntax (``"N.m"``, ``"m/s2"``, ``"kg.m2"``,
``"W/(m2.K)"``, ``"1"``: factors joined by ``.``, integer exponents written after the
symbol) or in pint's (``"m/s**2"``, ``"N*m"``); the unit symbols themselves are pint's (SI
prefixes, ``bar``, ``degC``, ``deg``, ``h``, ``l``, ``psi`` ...), plus the Modelica spellings
pint lacks (``Ohm``, ``USG``). :func:`parse_unit` gives a :class:`Unit`: exponents of the
seven SI base dimensions and the factor to the SI unit. pint is imported only for a string
this machine has not parsed before: parsed strings are kept in the cache directory
(:mod:`acausal.cache`).

:func:`convert_value` turns ``"2 bar"`` into the number in a declared unit (compile
overrides and ``simulate(params=...)`` accept such strings); the compiler's dimensional
check is :mod:`acausal.compiler.frontend.unit_check`.
"""

from __future__ import annotations

import json
import os
import re
import threading
from dataclasses import dataclass
from typing import Any

from acausal.cache import cache_dir

__all__ = ["Unit", "parse_unit", "convert_value", "format_dims", "BASE_SYMBOLS"]

BASE = ("[length]", "[mass]", "[time]", "[current]", "[temperature]", "[substance]",
        "[luminosity]")
BASE_SYMBOLS = ("m", "kg", "s", "A", "K", "mol", "cd")
ZERO = (0.0,) * 7
_PARSER_VERSION = 2
# Modelica spellings pint does not know, as pint expressions
_ALIASES = {"Ohm": "ohm", "USG": "US_liquid_gallon", "degF": "degree_Fahrenheit"}


@dataclass(frozen=True)
class Unit:
    """A parsed unit: ``dims`` (exponents of metre, kilogram, second, ampere, kelvin, mole,
    candela), ``scale`` (its size in SI units: 1e5 for ``bar``) and ``offset`` (``degC``:
    273.15, the SI value of its zero)."""

    text: str
    dims: tuple[float, ...]
    scale: float = 1.0
    offset: float = 0.0

    @property
    def dimensionless(self) -> bool:
        """True for ``"1"``, ``"rad"``, ``"%"`` (dimension one, whatever the scale)."""
        return self.dims == ZERO


_TOKEN = re.compile(r"\s*(?:(?P<num>\d+(?:\.\d*)?(?:[eE][+-]?\d+)?)|(?P<sym>[A-Za-z_%°Ωµμ]"
                    r"[A-Za-z_°]*)(?P<exp>[+-]?\d+)?|(?P<op>\*\*|\^|[./*()]))")
_lock = threading.Lock()
_parsed: dict[str, Unit] = {}
_disk: dict[str, Any] | None = None
_registry: Any = None


def _to_pint(text: str) -> str:
    """The pint expression of a unit string in the Modelica syntax (``"kg.m2/s2"`` ->
    ``"kg*(m)**2/(s)**2"``); strings in pint's own syntax pass through unchanged."""
    out: list[str] = []
    pos = 0
    prev = ""
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            if text[pos:].strip() == "":
                break
            raise ValueError(f"unexpected {text[pos:]!r}")
        pos = m.end()
        if m.group("num") is not None:
            out.append(m.group("num"))
            prev = "num"
        elif m.group("sym") is not None:
            if prev in ("sym", "num", ")"):
                out.append("*")
            sym = _ALIASES.get(m.group("sym"), m.group("sym"))
            exp = m.group("exp")
            out.append(f"({sym})**({int(exp)})" if exp is not None else sym)
            prev = "sym"
        else:
            op = m.group("op")
            out.append({".": "*", "^": "**"}.get(op, op))
            prev = op
    return "".join(out)


def _pint_registry() -> Any:
    global _registry
    if _registry is None:
        import pint

        try:
            _registry = pint.UnitRegistry(cache_folder=str(cache_dir() / "pint"))
        except Exception:  # a read-only or broken cache: parse the definitions again
            _registry = pint.UnitRegistry()
    return _registry


def _disk_cache() -> dict[str, Any]:
    """The parsed unit strings of earlier runs on this machine (empty if unreadable)."""
    global _disk
    if _disk is None:
        _disk = {}
        try:
            data = json.loads((cache_dir() / "units.json").read_text())
            if data.get("version") == _PARSER_VERSION:
                _disk = data.get("units", {})
        except (OSError, ValueError, AttributeError):
            pass
    return _disk


def _save_disk_cache() -> None:
    try:
        path = cache_dir() / "units.json"
        tmp = path.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(json.dumps({"version": _PARSER_VERSION, "units": _disk}))
        tmp.replace(path)
    except OSError:
        pass


def parse_unit(text: str) -> Unit:
    """The :class:`Unit` of a unit string; ``ValueError`` with the reason when it is not a
    unit (an unknown symbol such as ``"bananas"``, bad syntax). ``""`` is not a unit (it
    means "not given"): callers skip it."""
    text = text.strip()
    hit = _parsed.get(text)
    if hit is not None:
        return hit
    with _lock:
        cached = _disk_cache().get(text)
        if cached is not None:
            unit = Unit(text, tuple(cached[0]), cached[1], cached[2])
        else:
            unit = _parse_with_pint(text)
            _disk[text] = [list(unit.dims), unit.scale, unit.offset]
            _save_disk_cache()
        _parsed[text] = unit
    return unit


def _parse_with_pint(text: str) -> Unit:
    if text == "1":
        return Unit(text, ZERO)
    ureg = _pint_registry()
    try:
        expr = _to_pint(text)
        parsed = ureg.parse_units(expr) if expr else ureg.dimensionless
    except Exception as exc:  # pint raises several types; all mean "not a unit"
        reason = str(exc).split("\n")[0]
        raise ValueError(f"{text!r} is not a unit ({reason})") from None
    dims = parsed.dimensionality
    unknown = [k for k in dims if k not in BASE]
    if unknown:
        raise ValueError(f"{text!r} has dimensions outside SI ({', '.join(unknown)})")
    vec = tuple(float(dims.get(k, 0)) for k in BASE)
    q = ureg.Quantity
    offset = float(q(0.0, parsed).to_base_units().magnitude)  # degC: 273.15 K
    scale = float(q(1.0, parsed).to_base_units().magnitude) - offset
    return Unit(text, vec, scale, offset)


def convert_value(value: str, unit: str, what: str) -> float:
    """``"2 bar"`` in the unit ``unit`` (``"Pa"``: 2e5), for a parameter given with its
    unit. ``what`` names the parameter in errors (``ParameterError`` via ``ValueError``)."""
    if not unit:
        raise ValueError(f"{what} declares no unit, so {value!r} cannot be converted: "
                         "give a number")
    try:
        target = parse_unit(unit)
    except ValueError as exc:
        raise ValueError(f"{what}: its unit {exc}") from None
    m = re.match(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$", value)
    if m is None:
        raise ValueError(f"{what}: {value!r} is not a number with a unit (e.g. '2 bar')")
    number, text = float(m.group(1)), m.group(2).strip()
    given = parse_unit(text) if text else Unit("1", ZERO)
    if given.dims != target.dims:
        raise ValueError(f"{what}: {value!r} has dimension {format_dims(given.dims)}, but "
                         f"the parameter is in {unit} (dimension {format_dims(target.dims)})")
    si = number * given.scale + given.offset
    return (si - target.offset) / target.scale


_NAMED = {
    (2, 1, -3, -1, 0, 0, 0): "V", (2, 1, -3, -2, 0, 0, 0): "Ohm", (2, 1, -3, 0, 0, 0, 0): "W",
    (2, 1, -2, 0, 0, 0, 0): "J", (1, 1, -2, 0, 0, 0, 0): "N", (-1, 1, -2, 0, 0, 0, 0): "Pa",
    (0, 0, -1, 0, 0, 0, 0): "1/s", (-2, -1, 4, 2, 0, 0, 0): "F",
    (2, 1, -2, -2, 0, 0, 0): "H", (-2, -1, 3, 2, 0, 0, 0): "S", (0, 0, 1, 1, 0, 0, 0): "C",
}


def format_dims(dims: tuple[float, ...] | None) -> str:
    """A readable form of a dimension: ``"V (m2.kg/(s3.A))"``, ``"m/s"``, ``"1"``."""
    if dims is None:
        return "unknown"
    num, den = [], []
    for sym, e in zip(BASE_SYMBOLS, dims):
        if e == 0:
            continue
        k = abs(e)
        txt = sym if k == 1 else f"{sym}{int(k) if float(k).is_integer() else k:g}"
        (num if e > 0 else den).append(txt)
    if not num and not den:
        return "1"
    base = ".".join(num) or "1"
    if den:
        base += "/" + (den[0] if len(den) == 1 else f"({'.'.join(den)})")
    named = _NAMED.get(tuple(int(e) if float(e).is_integer() else e for e in dims))
    return f"{named} ({base})" if named and named != base else base
