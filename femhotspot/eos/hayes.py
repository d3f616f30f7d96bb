"""Hayes equation of state of the pure solid (thesis Appendix 1), with Ps0 = 0.

With x = rhos / rhos0, t3 = Cv Ts0 gov / rhos0 and t4 = akto / (rhos0 N (N - 1)):

    Ps(rhos, T) = Cv gov (T - Ts0) + (akto / N) (x^N - 1)
    es(rhos, T) = Cv (T - Ts0) - t3 (1 - 1/x) + t4 (x^(N-1) - (N-1)(1 - 1/x) - 1)

so the cold curve is Pc = (akto/N)(x^N - 1), ec = -t3 (1 - 1/x) + t4 (...).  The pair
is thermodynamically consistent, and the Grueneisen coefficient is gov / rhos.

Which N: the thesis (Appendix 1 and its listing) uses N = 9.8, and so does this
default, whose results docs/validation.md compares with the thesis'.  LANL EOSlib's
``Hayes=HMX`` entry (DATA/HMX.data) has the same K0 = 13.5 GPa, Cv = 1.5 kJ/(kg K) and
Gamma0 = 1.1 (2100/1900 = 1.105 here, up to rounding) but N = 9.3, "K0 & N from
hydrostatic data" (Olinger's, Proc. Int. Symp. on High Dynamic Pressures, 1978).  The
thesis does not say where its 9.8 comes from.  ``HayesEOS(N=9.3)`` is EOSlib's fit;
N sets how fast the cold pressure stiffens (at 1.1 x rhos0 the cold pressure is 2.7 %
lower with 9.3: 2.07 against 2.13 GPa).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._fields import INF, Validated, choice, param
from .._jit import jitable
from .base import SolidEOSBase

__all__ = ["HayesEOS", "t3", "t4"]


@dataclass(frozen=True)
class HayesEOS(Validated, SolidEOSBase):
    """Hayes equation of state of the pure solid (thesis Appendix 1), Ps0 = 0.

    Attributes
    ----------
    rhos0 : float
        Ambient solid density [kg/m3].
    Ts0 : float
        Ambient temperature [K].
    Cv : float
        Specific heat at constant volume, solid and liquid alike [J/(kg K)].
    gov : float
        rhos0 times the Grueneisen coefficient; Grueneisen = gov / rhos [kg/m3].
    akto : float
        First Hayes parameter (isothermal bulk modulus at ambient) [Pa].
    N : float
        Second Hayes parameter [-].
    eos : str
        ``"hayes"`` (the key that selects this EOS in a TOML ``[solid]`` section).
    """

    _section = "solid"
    kind = "hayes"
    rhos0: float = param(1900.0, "kg/m3", 0, INF, "Table 4.1", "ambient solid density")
    Ts0: float = param(300.0, "K", 0, INF, "Table 4.1", "ambient temperature")
    Cv: float = param(1500.0, "J/(kg K)", 0, INF, "Table 4.1; App. 1", "specific heat")
    gov: float = param(2100.0, "kg/m3", 0, INF, "Table 4.1; App. 1",  # type: ignore[assignment]
                       "rhos0 x Grueneisen coefficient")
    akto: float = param(1.35e10, "Pa", 0, INF, "Table 4.1; App. 1", "Hayes parameter akto")
    N: float = param(9.8, "-", 1, INF, "App. 1", "Hayes exponent N")
    eos: str = choice("hayes", ("hayes",), "equation of state", "App. 1 (Hayes EOS)")

    def _xn1(self, rhos: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(rhos, dtype=float) / self.rhos0
        return x, x ** (self.N - 1.0)

    def cold_pressure(self, rhos: ArrayLike) -> np.ndarray:
        x, xn1 = self._xn1(rhos)
        return hayes_pc(x, xn1, self.akto, self.N)

    def cold_stiffness(self, rhos: ArrayLike) -> np.ndarray:
        return hayes_dpc(self._xn1(rhos)[1], self.akto, self.rhos0)

    def cold_energy(self, rhos: ArrayLike) -> np.ndarray:
        x, xn1 = self._xn1(rhos)
        return hayes_ec(x, xn1, self.N, t3(self), t4(self))

    def kernel_params(self) -> tuple[float, ...]:
        """The constants compiled kernels take: (rhos0, akto, N, t3, t4, gov, Cv, Ts0)."""
        return (float(self.rhos0), float(self.akto), float(self.N), t3(self), t4(self),
                float(self.gov), float(self.Cv), float(self.Ts0))

    def cold_nd(self, D: float) -> Callable:
        """Closed-form nondimensional cold curve (plain arithmetic: floats stay floats)."""
        cp = self.cold_nd_params(D)

        def cold(x):
            return hayes_cold_nd(x, cp)

        return cold

    def cold_nd_params(self, D: float) -> tuple[float, float, float, float]:
        """Constants (ak, N, a3, a4) of :func:`hayes_cold_nd` for a wave of speed D [m/s]:
        akto / (rhos0 D^2), N, t3 / D^2, t4 / D^2."""
        e = D * D
        return (self.akto / (self.rhos0 * e), float(self.N), t3(self) / e, t4(self) / e)


def t3(solid: HayesEOS) -> float:
    """Hayes constant t3 = Cv Ts0 gov / rhos0 [J/kg]."""
    return solid.Cv * solid.Ts0 * solid.gov / solid.rhos0


def t4(solid: HayesEOS) -> float:
    """Hayes constant t4 = akto / (rhos0 N (N - 1)) [J/kg]."""
    return solid.akto / (solid.rhos0 * solid.N * (solid.N - 1.0))


# The cold curve in x = rhos / rhos0 and xn1 = x^(N-1) (one power serves all three),
# plain arithmetic on floats or arrays: the methods above call these, and so do the
# compiled kernels (femhotspot._jit).
@jitable
def hayes_pc(x, xn1, akto, N):
    """Cold pressure (akto / N) (x^N - 1) [Pa]."""
    return (akto / N) * (xn1 * x - 1.0)


@jitable
def hayes_dpc(xn1, akto, rhos0):
    """Cold stiffness dPc/drhos = akto x^(N-1) / rhos0 [m2/s2]."""
    return akto * xn1 / rhos0


@jitable
def hayes_ec(x, xn1, N, a3, a4):
    """Cold energy -t3 (1 - 1/x) + t4 (x^(N-1) - (N-1)(1 - 1/x) - 1) [J/kg]."""
    ix = 1.0 / x
    return -a3 * (1.0 - ix) + a4 * (xn1 - (N - 1.0) * (1.0 - ix) - 1.0)


@jitable
def hayes_cold_nd(x, cp):
    """Nondimensional cold curve (Pc*, dPc*/dx, ec*) at x = rhos / rhos0, with
    cp = :meth:`HayesEOS.cold_nd_params`: the three formulas above in units of
    rhos0 D^2 and D^2 (the ODE right-hand sides' cold curve, compiled or not)."""
    ak, n, a3, a4 = cp
    xn1 = x ** (n - 1.0)
    return hayes_pc(x, xn1, ak, n), hayes_dpc(xn1, ak, 1.0), hayes_ec(x, xn1, n, a3, a4)
