"""Plain functions for use inside model equations: tables and smooth helpers.

Every function here works on two kinds of input:

* CasADi symbolic expressions (:class:`casadi.SX`, also :class:`casadi.MX`): the result is an
  expression of the same kind that can be embedded in model equations and differentiated
  by CasADi's algorithmic differentiation;
* plain numbers (Python floats, numpy scalars and arrays): the result is a ``float`` when all
  inputs are scalars, else a numpy array of the broadcast shape. (A :class:`casadi.DM` input
  gives a ``DM`` result.)

Both paths run *the same* CasADi expression code (numeric inputs are evaluated by a
:class:`casadi.Function` compiled once from the symbolic expression, see :func:`elementwise`),
so a test on floats tests the expression graph used in a model.

Only CasADi elementary operations are used (``if_else``, ``fmax``, ``sqrt``, ...). In
particular there is no :func:`casadi.interpolant` (a lookup-table node cannot be embedded in an
``SX`` graph) and no Python branching on values that may be symbolic. The comparisons that
select a branch or a table segment are written in the relation-free form of
:func:`acausal.math.lt_noevent` / :func:`~acausal.math.le_noevent`: relations inside functions
never generate events (Modelica 8.5), and the compiler finds event relations by their opcodes.

Regularisations are chosen so that every function has a *finite* derivative everywhere: the
branch of an ``if_else`` that is not taken is still evaluated (and differentiated) by
CasADi, so each branch is written to be finite on the whole real line, e.g. by evaluating a
square root at ``fmax(|x|, delta)`` instead of at ``|x|``.
"""

from __future__ import annotations

import functools
import re
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from acausal.errors import ParameterError
from acausal.math import le_noevent, lt_noevent

__all__ = [
    "Table1D",
    "spline",
    "elementwise",
    "is_symbolic",
    "smooth_step",
    "smooth_abs",
    "smooth_max",
    "smooth_min",
    "smooth_sign",
    "reg_sqrt",
    "reg_pow",
]

F = TypeVar("F", bound=Callable[..., Any])

#: Types treated as symbolic: functions return expressions of these types unchanged.
_SYMBOLIC_TYPES = (ca.SX, ca.MX)
#: Types passed straight to the CasADi code (``DM`` too, so that decorated functions can call
#: each other on the ``DM`` values of the numeric path without converting back and forth).
_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


# ---------------------------------------------------------------------------------------------
# Symbolic / numeric dispatch
# ---------------------------------------------------------------------------------------------


def is_symbolic(*values: object) -> bool:
    """Tell whether any of ``values`` is a CasADi symbolic expression (``SX`` or ``MX``).

    Parameters
    ----------
    *values : object
        Arguments of a function call.

    Returns
    -------
    bool
        ``True`` if at least one value is an :class:`casadi.SX` or :class:`casadi.MX`.
    """
    return any(isinstance(v, _SYMBOLIC_TYPES) for v in values)


def _function_name(label: str) -> str:
    """A valid CasADi function name derived from ``label`` (letters, digits, single ``_``)."""
    name = re.sub(r"_+", "_", re.sub(r"[^0-9A-Za-z_]", "_", label)).strip("_")
    if not name or not name[0].isalpha() or name in ("null", "jac", "hess"):
        name = "f_" + name if name else "f"
    return name


class _CompiledScalarFunction:
    """A scalar CasADi ``Function`` built once from symbolic code, evaluated on numpy data.

    ``build(symbols)`` is called once with scalar ``SX`` symbols and returns one expression or
    a tuple of expressions; they are compiled into one function from the vector of inputs to
    the vector of outputs. Scalar calls go through a CasADi ``FunctionBuffer`` (about a
    microsecond, which matters for ODE right-hand sides in tests); array calls broadcast the
    arguments with numpy and evaluate the function mapped over the elements (the map is
    cached per size).
    """

    def __init__(self, name: str, n_in: int, build: Callable[[list[ca.SX]], Any]) -> None:
        syms = [ca.SX.sym(f"x{i}") for i in range(n_in)]
        out = build(syms)
        self.is_tuple = isinstance(out, tuple)
        outs = list(out) if self.is_tuple else [out]
        self.n_in = n_in
        self.n_out = len(outs)
        self.function = ca.Function(_function_name(name), [ca.vertcat(*syms)],
                                    [ca.vertcat(*[ca.SX(o) for o in outs])])
        self._maps: dict[int, ca.Function] = {}
        self._arg = np.zeros(n_in)
        self._res = np.zeros(self.n_out)
        self._lock = threading.Lock()  # the buffer is shared memory
        try:
            buffer, self._eval = self.function.buffer()
            buffer.set_arg(0, memoryview(self._arg))
            buffer.set_res(0, memoryview(self._res))
            self._buffer = buffer  # keep alive: it owns the evaluation memory
        except (AttributeError, NotImplementedError, RuntimeError):  # older CasADi
            self._eval = None

    def _pack(self, res: Sequence[Any]) -> Any:
        return tuple(res) if self.is_tuple else res[0]

    def __call__(self, values: Sequence[object]) -> Any:
        if all(isinstance(v, (float, int)) for v in values):  # fast path
            if self._eval is not None:
                with self._lock:
                    self._arg[:] = values
                    self._eval()
                    res = [float(r) for r in self._res]
                return self._pack(res)
            out = self.function.call([np.array(values, dtype=float)])[0]
            return self._pack([float(r) for r in np.asarray(out.full()).ravel()])
        arrays = [np.asarray(v, dtype=float) for v in values]
        try:
            bcast = np.broadcast_arrays(*arrays)
        except ValueError as exc:
            raise ValueError(f"{self.function.name()}: arguments cannot be broadcast "
                             f"together: {exc}") from None
        shape = bcast[0].shape if bcast else ()
        size = int(np.prod(shape))
        if size == 0:
            return self._pack([np.zeros(shape) for _ in range(self.n_out)])
        fmap = self._maps.get(size)
        if fmap is None:
            if len(self._maps) >= 16:
                self._maps.clear()
            fmap = self._maps[size] = self.function.map(size)
        stacked = np.stack([b.reshape(-1) for b in bcast]) if bcast else np.zeros((0, size))
        out = np.asarray(fmap.call([stacked])[0].full(), dtype=float)
        if not shape:
            return self._pack([float(o) for o in out.ravel()])
        return self._pack([out[k].reshape(shape) for k in range(self.n_out)])


def elementwise(func: F) -> F:
    """Make a function written with CasADi operations accept floats and numpy arrays too.

    The decorated function is called unchanged when any argument (positional or keyword) is
    a CasADi matrix (``SX``, ``MX``, or ``DM``, which then gives a ``DM``). Otherwise its
    symbolic expression is built once (per combination of positional count and keyword
    names) on scalar ``SX`` symbols and compiled into a :class:`casadi.Function`; the numeric
    arguments are broadcast against each other with numpy and the function is evaluated on
    them elementwise. The result is a ``float`` for scalar inputs and a numpy array of the
    broadcast shape otherwise; tuple results give tuples.

    So the numeric path evaluates exactly the expression graph that a model embeds.

    Parameters
    ----------
    func : callable
        A function of numeric arguments only, written with CasADi elementary operations
        (``ca.if_else``, ``ca.fmax``, ``ca.sqrt``, ...) and without Python branching on the
        values of its arguments.

    Returns
    -------
    callable
        The wrapped function, with the same signature and docstring.

    Examples
    --------
    >>> import casadi as ca
    >>> @elementwise
    ... def hypot(a, b):
    ...     return ca.sqrt(a**2 + b**2)
    >>> hypot(3.0, 4.0)
    5.0
    >>> hypot([3.0, 5.0], [4.0, 12.0])
    array([ 5., 13.])
    >>> isinstance(hypot(ca.SX.sym("a"), 4.0), ca.SX)
    True
    """
    compiled: dict[tuple[int, tuple[str, ...]], _CompiledScalarFunction] = {}

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        values = (*args, *kwargs.values())
        if any(isinstance(v, _CASADI_TYPES) for v in values):
            return func(*args, **kwargs)
        n_pos = len(args)
        names = tuple(kwargs)
        key = (n_pos, names)
        fn = compiled.get(key)
        if fn is None:
            def build(syms: list[ca.SX]) -> Any:
                return func(*syms[:n_pos], **dict(zip(names, syms[n_pos:])))

            fn = compiled[key] = _CompiledScalarFunction(func.__name__, len(values), build)
        return fn(values)

    return wrapper  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------------
# Smooth helpers
# ---------------------------------------------------------------------------------------------


@elementwise
def smooth_step(x: Any) -> Any:
    """C¹ step from 0 to 1 on ``[0, 1]``: ``x²(3 − 2x)``, clamped outside.

    Used for valve and reducer openings and for blending two laws over an interval: the
    value and the first derivative are continuous everywhere (the slope ``6x(1 − x)``
    vanishes at both ends), so a Newton solver sees no kink. ``smooth_step(1 − x) =
    1 − smooth_step(x)``, which keeps blended laws symmetric.

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Normalised argument; 0 and below gives 0, 1 and above gives 1.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``xc²(3 − 2 xc)`` with ``xc = min(max(x, 0), 1)``.

    Examples
    --------
    >>> smooth_step(0.5), smooth_step(-1.0), smooth_step(2.0)
    (0.5, 0.0, 1.0)
    """
    xc = ca.fmin(ca.fmax(x, 0.0), 1.0)
    return xc * xc * (3.0 - 2.0 * xc)


@elementwise
def smooth_abs(x: Any, eps: Any) -> Any:
    """Smooth absolute value ``sqrt(x² + eps²)``.

    C^∞, always ``>= |x|`` and ``> 0`` (so it is safe as a divisor), with an error of at most
    ``eps`` (at ``x = 0``) that decays like ``eps²/(2|x|)``. Its derivative is
    :func:`smooth_sign`.

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Argument.
    eps : float or casadi.SX
        Smoothing width, > 0, in the units of ``x``.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``sqrt(x² + eps²)``.

    Examples
    --------
    >>> round(smooth_abs(-3.0, 4.0), 12)
    5.0
    """
    return ca.sqrt(x * x + eps * eps)


@elementwise
def smooth_sign(x: Any, eps: Any) -> Any:
    """Smooth sign function ``x / sqrt(x² + eps²)``, the derivative of :func:`smooth_abs`.

    Odd, monotone, C^∞, in ``(−1, 1)``; reaches ``±0.995`` at ``|x| = 10 eps``.

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Argument.
    eps : float or casadi.SX
        Smoothing width, > 0, in the units of ``x``.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``x / sqrt(x² + eps²)``.

    Examples
    --------
    >>> smooth_sign(0.0, 1.0)
    0.0
    """
    return x / ca.sqrt(x * x + eps * eps)


@elementwise
def smooth_max(a: Any, b: Any, eps: Any) -> Any:
    """Smooth maximum ``(a + b + smooth_abs(a − b, eps)) / 2``.

    C^∞, symmetric in ``a`` and ``b``, never below ``max(a, b)`` and at most ``eps/2`` above
    it (at ``a = b``).

    Parameters
    ----------
    a, b : float, array_like or casadi.SX
        Arguments.
    eps : float or casadi.SX
        Smoothing width, > 0.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        The smooth maximum.

    Examples
    --------
    >>> round(smooth_max(1.0, 3.0, 1e-6), 9)
    3.0
    """
    d = a - b
    return 0.5 * (a + b + ca.sqrt(d * d + eps * eps))


@elementwise
def smooth_min(a: Any, b: Any, eps: Any) -> Any:
    """Smooth minimum ``(a + b − smooth_abs(a − b, eps)) / 2``.

    C^∞, symmetric, never above ``min(a, b)`` and at most ``eps/2`` below it.

    Parameters
    ----------
    a, b : float, array_like or casadi.SX
        Arguments.
    eps : float or casadi.SX
        Smoothing width, > 0.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        The smooth minimum.

    Examples
    --------
    >>> round(smooth_min(1.0, 3.0, 1e-6), 9)
    1.0
    """
    d = a - b
    return 0.5 * (a + b - ca.sqrt(d * d + eps * eps))


@elementwise
def reg_pow(x: Any, n: Any, delta: Any) -> Any:
    """Regularised signed power ``sign(x)·|x|ⁿ``, C¹ with a finite slope at ``x = 0``.

    For ``|x| >= delta`` the result is exactly ``sign(x)·|x|ⁿ``. For ``|x| < delta`` it is the
    odd cubic ``x·(a + b·x²)`` that matches value and slope at ``±delta``:
    ``a = (3 − n)/2 · deltaⁿ⁻¹`` and ``b = (n − 1)/2 · deltaⁿ⁻³``. The result is therefore C¹
    everywhere, with slope ``a`` at the origin (instead of the infinite slope of ``|x|ⁿ`` for
    ``n < 1``) — the usual regularisation of turbulent orifice and friction laws, so that a
    Newton solver never sees an infinite derivative at zero flow.

    The cubic is monotone for ``0 < n < 3``, which covers the use cases (``n = 1/2`` for
    orifices, ``n = 2`` for quadratic resistances, ``n = 7/4`` for Blasius).

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Argument.
    n : float or casadi.SX
        Exponent, ``0 < n < 3``.
    delta : float or casadi.SX
        Half-width of the regularisation zone, > 0, in the units of ``x``.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        The regularised signed power.

    Examples
    --------
    >>> reg_pow(-4.0, 0.5, 1.0)
    -2.0
    >>> reg_pow(0.0, 0.5, 1.0)
    0.0
    """
    ax = ca.fabs(x)
    # Outer branch written as x·|x|ⁿ⁻¹ at max(|x|, delta): finite (with finite derivative)
    # everywhere, also where it is not selected (CasADi evaluates both branches).
    outer = x * ca.power(ca.fmax(ax, delta), n - 1.0)
    a = 0.5 * (3.0 - n) * ca.power(delta, n - 1.0)
    b = 0.5 * (n - 1.0) * ca.power(delta, n - 3.0)
    inner = x * (a + b * x * x)
    return ca.if_else(le_noevent(ax, delta), inner, outer)  # no event (Modelica 8.5)


@elementwise
def reg_sqrt(x: Any, delta: Any) -> Any:
    """Regularised signed square root ``sign(x)·sqrt(|x|)``, C¹, finite slope at 0.

    Exactly ``sign(x)·sqrt(|x|)`` for ``|x| >= delta``; inside, the odd cubic
    ``(x/sqrt(delta))·(5 − (x/delta)²)/4`` which matches value and slope at ``±delta``
    (C¹, monotone, slope ``1.25/sqrt(delta)`` at 0). This is :func:`reg_pow` with ``n = 1/2``,
    used for regularised orifice laws ``ṁ = k·reg_sqrt(Δp, Δp_lin)``.

    A C⁰ variant (straight line through ``±(delta, sqrt(delta))``) is not provided on purpose:
    the kink at ``±delta`` costs Newton iterations and step rejections.

    Parameters
    ----------
    x : float, array_like or casadi.SX
        Argument (e.g. a pressure difference).
    delta : float or casadi.SX
        Half-width of the regularisation zone, > 0, in the units of ``x``.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        The regularised signed square root.

    Examples
    --------
    >>> reg_sqrt(9.0, 1.0), reg_sqrt(-9.0, 1.0)
    (3.0, -3.0)
    """
    ax = ca.fabs(x)
    outer = x / ca.sqrt(ca.fmax(ax, delta))
    xi = x / delta
    inner = x / ca.sqrt(delta) * (5.0 - xi * xi) / 4.0
    return ca.if_else(le_noevent(ax, delta), inner, outer)  # no event (Modelica 8.5)


# ---------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------

_METHODS = ("pchip", "linear", "akima", "cubic")
_EXTRAPOLATIONS = ("hold", "linear")


def _pchip_slopes(h: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Knot slopes of the monotone PCHIP interpolant (Fritsch–Carlson with Fritsch–Butland
    weighted harmonic means; one-sided shape-preserving end slopes, Moler's ``pchiptx``)."""
    n = m.size + 1
    d = np.zeros(n)
    if n == 2:
        d[:] = m[0]
        return d
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    same_sign = (np.sign(m[1:]) == np.sign(m[:-1])) & (m[1:] != 0.0) & (m[:-1] != 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
    d[1:-1] = np.where(same_sign, 1.0 / np.where(same_sign, whmean, 1.0), 0.0)

    def edge(h0: float, h1: float, m0: float, m1: float) -> float:
        de = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(de) != np.sign(m0):
            return 0.0
        if np.sign(m0) != np.sign(m1) and abs(de) > 3.0 * abs(m0):
            return 3.0 * m0
        return float(de)

    d[0] = edge(h[0], h[1], m[0], m[1])
    d[-1] = edge(h[-1], h[-2], m[-1], m[-2])
    return d


def _akima_slopes(m: np.ndarray) -> np.ndarray:
    """Knot slopes of Akima's (1970) interpolant, with the usual linear extrapolation of the
    secant slopes by two segments at each end (as in scipy's ``Akima1DInterpolator``)."""
    n = m.size + 1
    if n == 2:
        return np.full(2, m[0])
    mm = np.empty(n + 3)
    mm[2:-2] = m
    mm[1] = 2.0 * mm[2] - mm[3]
    mm[0] = 2.0 * mm[1] - mm[2]
    mm[-2] = 2.0 * mm[-3] - mm[-4]
    mm[-1] = 2.0 * mm[-2] - mm[-3]
    dm = np.abs(np.diff(mm))
    w1 = dm[2:]  # |m_{i+1} − m_i|   (weights the left secant m_{i-1})
    w2 = dm[:-2]  # |m_{i-1} − m_{i-2}| (weights the right secant m_i)
    wsum = w1 + w2
    left, right = mm[1:-2], mm[2:-1]
    d = 0.5 * (left + right)  # slope where Akima's weights are undefined (0/0)
    ok = wsum > 1e-9 * np.max(wsum)
    d[ok] = left[ok] + (w2[ok] / wsum[ok]) * (right[ok] - left[ok])
    return d


def _cubic_slopes(x: np.ndarray, y: np.ndarray, h: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Knot slopes of the C² cubic spline with not-a-knot end conditions.

    Interior rows are C² continuity, ``h_i s_{i-1} + 2(h_{i-1} + h_i) s_i + h_{i-1} s_{i+1} =
    3(h_i m_{i-1} + h_{i-1} m_i)``; the first and last rows impose a continuous third
    derivative at the second and the second-last knot. With 3 points both conditions
    coincide and the spline is the interpolating parabola; with 2 points it is the line.
    """
    n = x.size
    if n == 2:
        return np.full(2, m[0])
    if n == 3:
        d2 = (m[1] - m[0]) / (x[2] - x[0])
        return m[0] + d2 * (2.0 * x - x[0] - x[1])
    a = np.zeros((n, n))
    b = np.zeros(n)
    for i in range(1, n - 1):
        a[i, i - 1] = h[i]
        a[i, i] = 2.0 * (h[i - 1] + h[i])
        a[i, i + 1] = h[i - 1]
        b[i] = 3.0 * (h[i] * m[i - 1] + h[i - 1] * m[i])
    # third derivative of a Hermite cubic on segment k: 6 (s_k + s_{k+1} − 2 m_k) / h_k²
    a[0, :3] = [1.0 / h[0] ** 2, 1.0 / h[0] ** 2 - 1.0 / h[1] ** 2, -1.0 / h[1] ** 2]
    b[0] = 2.0 * m[0] / h[0] ** 2 - 2.0 * m[1] / h[1] ** 2
    a[-1, -3:] = [1.0 / h[-2] ** 2, 1.0 / h[-2] ** 2 - 1.0 / h[-1] ** 2, -1.0 / h[-1] ** 2]
    b[-1] = 2.0 * m[-2] / h[-2] ** 2 - 2.0 * m[-1] / h[-1] ** 2
    return np.linalg.solve(a, b)


class Table1D:
    """A one-dimensional interpolation table usable inside model equations.

    The table is a piecewise cubic ``y(u) = c0 + c1 t + c2 t² + c3 t³``, ``t = u − x_k`` on
    ``[x_k, x_{k+1})``, whose coefficients are computed once with numpy. Calling the table
    on a symbolic ``u`` selects the segment coefficients with a *balanced* tree of
    ``ca.if_else`` on the breakpoints (depth ``log2(n)``; the comparisons are shared by the
    coefficients) and evaluates a single Horner polynomial, so the expression is an ordinary
    ``SX`` graph: embeddable, differentiable, and cheap for tens of points. No
    :func:`casadi.interpolant` is used.

    Parameters
    ----------
    x : array_like
        Breakpoints, 1-D, finite, strictly increasing, at least 2.
    y : array_like
        Values at the breakpoints, finite, same length as ``x``.
    method : {"pchip", "linear", "akima", "cubic"}, default "pchip"
        * ``"pchip"``: monotone piecewise cubic Hermite (Fritsch–Carlson/Butland), C¹; keeps
          monotone data monotone and never overshoots. Identical to
          :class:`scipy.interpolate.PchipInterpolator`.
        * ``"linear"``: piecewise linear, C⁰; identical to :func:`numpy.interp` inside.
        * ``"akima"``: Akima (1970), C¹, little overshoot; identical to
          :class:`scipy.interpolate.Akima1DInterpolator` (``method="akima"``).
        * ``"cubic"``: C² cubic spline with *not-a-knot* end conditions (3 points: the
          parabola; 2 points: the line); identical to :class:`scipy.interpolate.CubicSpline`
          with its default ``bc_type``. Can overshoot.
    extrapolation : {"hold", "linear"}, default "hold"
        Outside ``[x[0], x[-1]]``: ``"hold"`` keeps the end value (derivative 0; the slope
        jumps at the end knot unless the end slope is 0); ``"linear"`` continues with the end
        tangent (C¹ for the C¹ methods).
    name : str, optional
        Used in error messages and ``repr``.

    Raises
    ------
    ParameterError
        If the data are not 1-D, of different length, shorter than 2, not finite or not
        strictly increasing in ``x``, or if ``method``/``extrapolation`` is unknown.

    Examples
    --------
    >>> tbl = Table1D([0.0, 1.0, 2.0], [0.0, 1.0, 4.0], method="linear")
    >>> tbl(1.5)
    2.5
    >>> import casadi as ca
    >>> u = ca.SX.sym("u")
    >>> f = ca.Function("f", [u], [tbl(u)])
    >>> float(f(0.5))
    0.5
    """

    def __init__(self, x: Any, y: Any, method: str = "pchip", extrapolation: str = "hold",
                 name: str | None = None) -> None:
        self.name = name
        label = f"Table1D {name!r}" if name else "Table1D"
        if method not in _METHODS:
            raise ParameterError(f"{label}: unknown method {method!r}; expected one of "
                                 f"{', '.join(map(repr, _METHODS))}", path=name or "",
                                 value=method)
        if extrapolation not in _EXTRAPOLATIONS:
            raise ParameterError(f"{label}: unknown extrapolation {extrapolation!r}; expected "
                                 f"one of {', '.join(map(repr, _EXTRAPOLATIONS))}",
                                 path=name or "", value=extrapolation)
        xa = self._validate_array(x, "x", label)
        ya = self._validate_array(y, "y", label)
        if xa.size != ya.size:
            raise ParameterError(f"{label}: x and y must have the same length, got "
                                 f"{xa.size} and {ya.size}", path=name or "")
        if xa.size < 2:
            raise ParameterError(f"{label}: at least 2 points are needed, got {xa.size}",
                                 path=name or "")
        h = np.diff(xa)
        bad = np.flatnonzero(h <= 0.0)
        if bad.size:
            k = int(bad[0])
            raise ParameterError(f"{label}: x must be strictly increasing, but x[{k + 1}] = "
                                 f"{float(xa[k + 1])!r} <= x[{k}] = {float(xa[k])!r}",
                                 path=name or "", value=xa)
        xa.setflags(write=False)
        ya.setflags(write=False)
        self.x = xa
        self.y = ya
        self.method = method
        self.extrapolation = extrapolation

        m = np.diff(ya) / h
        if method == "linear":
            d = None
        elif method == "pchip":
            d = _pchip_slopes(h, m)
        elif method == "akima":
            d = _akima_slopes(m)
        else:
            d = _cubic_slopes(xa, ya, h, m)

        # Interior segments in local coordinates t = u − x_k.
        c0 = ya[:-1].copy()
        if d is None:
            c1, c2, c3 = m.copy(), np.zeros_like(m), np.zeros_like(m)
            d_left, d_right = m[0], m[-1]
        else:
            c1 = d[:-1].copy()
            c2 = (3.0 * m - 2.0 * d[:-1] - d[1:]) / h
            c3 = (d[:-1] + d[1:] - 2.0 * m) / h**2
            d_left, d_right = d[0], d[-1]
        if extrapolation == "hold":
            d_left = d_right = 0.0
        # Two exterior segments: (−inf, x0) and [x_{n-1}, inf), both linear (or constant).
        self._xref = np.concatenate([[xa[0]], xa[:-1], [xa[-1]]])
        self._coef = np.stack([
            np.concatenate([[ya[0]], c0, [ya[-1]]]),
            np.concatenate([[d_left], c1, [d_right]]),
            np.concatenate([[0.0], c2, [0.0]]),
            np.concatenate([[0.0], c3, [0.0]]),
        ])

    @staticmethod
    def _validate_array(v: Any, what: str, label: str) -> np.ndarray:
        try:
            arr = np.array(v, dtype=float)  # a copy: frozen below
        except (TypeError, ValueError):
            raise ParameterError(f"{label}: {what} must be a sequence of numbers, got "
                                 f"{v!r}", value=v) from None
        if arr.ndim != 1:
            raise ParameterError(f"{label}: {what} must be 1-D, got shape {arr.shape}",
                                 value=v)
        if not np.all(np.isfinite(arr)):
            k = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise ParameterError(f"{label}: {what} must be finite, but {what}[{k}] = "
                                 f"{float(arr[k])!r}", value=v)
        return arr

    # -- evaluation ---------------------------------------------------------------------------

    def _select(self, u: Any, coef: np.ndarray) -> list[Any]:
        """Select per-segment values (rows of ``coef``, columns = segments) for ``u``.

        Segment 0 is ``(−inf, x0)``, segment k (1 ≤ k ≤ n−1) is ``[x_{k−1}, x_k)`` and segment
        n is ``[x_{n−1}, inf)``; the boundary between segments k−1 and k is ``x[k−1]``.
        """
        x = self.x

        def build(lo: int, hi: int) -> list[Any]:
            if hi - lo == 1:
                return [float(c) for c in coef[:, lo]]
            mid = (lo + hi) // 2
            left, right = build(lo, mid), build(mid, hi)
            cond = lt_noevent(u, float(x[mid - 1]))  # relation-free: tables never generate events
            out = []
            for a, b in zip(left, right):
                # Equal constants need no switch (e.g. the zero c2, c3 of linear tables).
                if isinstance(a, float) and isinstance(b, float) and a == b:
                    out.append(a)
                else:
                    out.append(ca.if_else(cond, a, b))
            return out

        return build(0, coef.shape[1])

    def _evaluate(self, u: Any, derivative: bool) -> Any:
        if derivative:
            c = self._coef
            coef = np.stack([self._xref, c[1], 2.0 * c[2], 3.0 * c[3]])
            xref, a0, a1, a2 = self._select(u, coef)
            t = u - xref
            return a0 + t * (a1 + t * a2)
        xref, a0, a1, a2, a3 = self._select(u, np.vstack([self._xref, self._coef]))
        t = u - xref
        return a0 + t * (a1 + t * (a2 + t * a3))

    def __call__(self, u: Any) -> Any:
        """Evaluate the table at ``u`` (float, array_like or ``SX``/``MX`` expression).

        Parameters
        ----------
        u : float, array_like or casadi.SX
            Abscissa.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            Interpolated value, of the kind described in the module docstring.
        """
        if isinstance(u, _CASADI_TYPES):
            return self._evaluate(u, derivative=False)
        return self._compiled(derivative=False)([u])

    def derivative(self, u: Any) -> Any:
        """Evaluate the first derivative ``dy/du`` of the table at ``u``.

        Parameters
        ----------
        u : float, array_like or casadi.SX
            Abscissa.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            Exact derivative of the piecewise polynomial (0 outside the range for
            ``extrapolation="hold"``). For symbolic ``u`` it equals CasADi's
            ``jacobian(tbl(u), u)``.
        """
        if isinstance(u, _CASADI_TYPES):
            return self._evaluate(u, derivative=True)
        return self._compiled(derivative=True)([u])

    def _compiled(self, derivative: bool) -> _CompiledScalarFunction:
        """The numeric evaluator (a compiled CasADi Function of the same expression)."""
        cache = self.__dict__.setdefault("_numeric", {})
        fn = cache.get(derivative)
        if fn is None:
            label = (self.name or "table") + ("_derivative" if derivative else "")
            fn = cache[derivative] = _CompiledScalarFunction(
                label, 1, lambda syms: self._evaluate(syms[0], derivative=derivative))
        return fn

    def __getstate__(self) -> dict[str, Any]:
        # The compiled numeric evaluators hold CasADi buffers; rebuild them after unpickling.
        state = self.__dict__.copy()
        state.pop("_numeric", None)
        return state

    @property
    def n_points(self) -> int:
        """Number of breakpoints."""
        return int(self.x.size)

    def __repr__(self) -> str:
        name = f"{self.name!r}, " if self.name else ""
        return (f"Table1D({name}{self.n_points} points on [{self.x[0]:g}, {self.x[-1]:g}], "
                f"method={self.method!r}, extrapolation={self.extrapolation!r})")


def spline(x: Any, y: Any, extrapolation: str = "hold", name: str | None = None) -> Table1D:
    """Monotone C¹ interpolation of tabulated data: ``Table1D(x, y, method="pchip")``.

    The default for characteristic curves (valve area factor, torque coefficient): PCHIP
    keeps monotone data monotone and does not overshoot, which a C² spline may do.

    Parameters
    ----------
    x, y : array_like
        Breakpoints (strictly increasing) and values; see :class:`Table1D`.
    extrapolation : {"hold", "linear"}, default "hold"
        Behaviour outside the data range.
    name : str, optional
        Used in error messages.

    Returns
    -------
    Table1D
        The PCHIP table.

    Raises
    ------
    ParameterError
        On invalid data, see :class:`Table1D`.

    Examples
    --------
    >>> f = spline([0.0, 1.0, 2.0], [0.0, 1.0, 1.0])
    >>> f(1.0)
    1.0
    """
    return Table1D(x, y, method="pchip", extrapolation=extrapolation, name=name)
