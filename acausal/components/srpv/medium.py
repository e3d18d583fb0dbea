"""Gas media for the self-regulating pneumatic valve (SRPV) library.

A medium object holds the gas properties (``R``, ``kappa``, ``mu``) *once*; the model passes
it down to its components, which call its methods instead of copying the constants. All
methods accept floats, numpy arrays and CasADi ``SX``/``MX`` expressions (see
:mod:`acausal.functions`).

Reference: srpv-physics.md §2 (air as an ideal gas with constant properties, no substance
balance).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import casadi as ca

from acausal.errors import ParameterError
from acausal.functions import elementwise

__all__ = ["IdealGas", "Air"]


@elementwise
def _speed_of_sound(kappa: Any, R: Any, T: Any) -> Any:
    return ca.sqrt(kappa * R * T)


@dataclass(frozen=True)
class IdealGas:
    """Calorically perfect ideal gas: ``p = ρ R T``, constant ``c_p`` and ``c_v``.

    Specific enthalpy and internal energy are counted from 0 K (``h = c_p T``,
    ``u = c_v T``), the convention of the pipe and valve equations (stagnation enthalpy
    ``h₀ = c_p T + u²/2``, srpv-physics.md §2.2).

    Parameters
    ----------
    R : float
        Specific gas constant [J/(kg K)], > 0.
    kappa : float
        Isentropic exponent ``c_p/c_v`` [-], > 1.
    mu : float, default 1.8e-5
        Dynamic viscosity [Pa s], > 0 (used by the sensing-line resistance).
    name : str, default "IdealGas"
        Label for messages and ``repr``.

    Raises
    ------
    ParameterError
        If ``R <= 0``, ``kappa <= 1`` or ``mu <= 0`` (checked for real numbers only, so a
        medium may also carry symbolic properties).

    Examples
    --------
    >>> gas = IdealGas(R=287.0, kappa=1.4)
    >>> round(gas.cp, 9), round(gas.cv, 9)
    (1004.5, 717.5)
    >>> round(gas.rho(1e5, 293.15), 4)
    1.1886
    """

    R: Any
    kappa: Any
    mu: Any = 1.8e-5
    name: str = field(default="IdealGas", compare=False)

    def __post_init__(self) -> None:
        checks = (("R", self.R, 0.0), ("kappa", self.kappa, 1.0), ("mu", self.mu, 0.0))
        for what, value, bound in checks:
            if isinstance(value, Real) and not float(value) > bound:
                raise ParameterError(f"{self.name}: {what} must be > {bound:g}, got {value!r}",
                                     path=f"{self.name}.{what}", value=value)

    @property
    def cp(self) -> Any:
        """Specific heat at constant pressure ``κR/(κ−1)`` [J/(kg K)]."""
        return self.kappa * self.R / (self.kappa - 1.0)

    @property
    def cv(self) -> Any:
        """Specific heat at constant volume ``R/(κ−1)`` [J/(kg K)]."""
        return self.R / (self.kappa - 1.0)

    def h(self, T: Any) -> Any:
        """Specific enthalpy ``c_p T`` [J/kg] at temperature ``T`` [K]."""
        return self.cp * T

    def u(self, T: Any) -> Any:
        """Specific internal energy ``c_v T`` [J/kg] at temperature ``T`` [K]."""
        return self.cv * T

    def T_from_h(self, h: Any) -> Any:
        """Temperature ``h / c_p`` [K] from specific enthalpy ``h`` [J/kg]."""
        return h / self.cp

    def T_from_u(self, u: Any) -> Any:
        """Temperature ``u / c_v`` [K] from specific internal energy ``u`` [J/kg]."""
        return u / self.cv

    def rho(self, p: Any, T: Any) -> Any:
        """Density ``p / (R T)`` [kg/m³] from pressure [Pa] and temperature [K]."""
        return p / (self.R * T)

    def p(self, rho: Any, T: Any) -> Any:
        """Pressure ``ρ R T`` [Pa] from density [kg/m³] and temperature [K]."""
        return rho * self.R * T

    def T(self, p: Any, rho: Any) -> Any:
        """Temperature ``p / (ρ R)`` [K] from pressure [Pa] and density [kg/m³]."""
        return p / (rho * self.R)

    def a(self, T: Any) -> Any:
        """Speed of sound ``sqrt(κ R T)`` [m/s] at temperature ``T`` [K]."""
        return _speed_of_sound(self.kappa, self.R, T)


#: Dry air with constant properties (srpv-physics.md §3: κ = 1.4, R = 287 J/(kg K),
#: μ = 1.8e-5 Pa s).
Air = IdealGas(R=287.0, kappa=1.4, mu=1.8e-5, name="Air")
