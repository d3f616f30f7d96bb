"""The steady two-wave structure of a weak impact (u_yield < up < up_min).

Below the single-wave limit (up_min = 106.07 m/s for HMX at phi0 = 0.81) a constant
piston drives two waves, each steady in its own frame (the transient solver shows it,
docs/validation.md):

* the **precursor**, a viscoelastic wave at D_min (748.17 m/s) from the ambient bed to
  the yield state (phi_y = fp + (phi0 - fp)/cf, phit = phi0, u_y = 14.40 m/s): the
  single-wave machinery of :mod:`femhotspot.steady.bulk` with phit frozen; its end is
  approached exponentially and the integration stops, as for any wave, at
  ``bulk.end_tolerance`` of the rise;
* the **plastic wave**, a steady compaction wave at the slower D2 from the yield state
  to the end state whose particle speed is up: the same equations with the yield
  state's conservation constants (:meth:`femhotspot.material.scaling.WaveScales.of`
  with ``upstream``), started, like a subsonic head, by a perturbation of phi above
  phi_y.  Its end state is :func:`femhotspot.steady.endstate.two_wave_state`'s.

:class:`TwoWaveSolution` lays them on one material axis: xi from 0 at the precursor's
head through the precursor, then the plastic wave from its head on (xi_yield, the
junction).  Positions are those of each wave's own frame, laid end to end; the
material time ``t`` runs on through both.  ``v`` is relative to each wave's own
frame; ``u`` (lab frame), the fluxes and every cumulative heat run through.

What the steady idealisation leaves out: the plateau between the waves.  Behind a
piston that started at t = 0 it is a region at the yield state whose length grows as
(D_min - D2) t; a parcel that met the precursor at distance X from the piston's start
waits there for about X (D_min - D2) / (D_min (D2 - u_y)) before the plastic wave
arrives (0 at the piston, ~1.2 X / D_min at 60 m/s).  The composite has no plateau: a
grain enters the plastic wave as the precursor left it.  On the plateau the bulk state
is constant and a grain only conducts, so its enthalpy evens out between its extremes
(a maximum principle), and by the comparison principle of the enthalpy (heat and
melting) equation two grains whose enthalpies differ by at most dH at the plastic
wave's head differ by at most dH after it.  The peak grain temperature of a parcel
with any dwell on the plateau therefore lies within ``plateau_spread`` = (max - min of
the grain's temperature at the precursor's end) of the composite's T_peak: exact for
an inert grain with constant Cv; with Cv(T) scale it by the largest Cv_ref/Cv(T);
with reacting kinetics (which feed back on temperature) it is not a bound.

The precursor's contact heating, a modelling choice stated: the precursor carries no
plastic work (phit is frozen, beta dphit = 0), but it dissipates by the compaction
viscosity, (Ps - beta) dphi, and the model has one channel for compaction dissipation:
it is E_c and is deposited into the hot spot, like the plastic wave's (the rest, the
compression heat, uniformly).  In the bulk it is small (~0.5 K of bulk rise at
phi0 = 0.81); concentrated in the hot spot it is not: at 60 m/s (FE P1, nr 100) the
grain's temperatures at the junction span ``plateau_spread`` = 3.1 K, the hottest node
303.6 K.  Spreading the viscous part uniformly instead (it is a bulk viscosity of the
granular skeleton, not a contact-localised plastic flow) would make the spread a
fraction of a kelvin; the thesis' model, followed here, does not distinguish them.

The junction: the precursor's integration stops at ``bulk.end_tolerance`` of its
rise and the plastic wave starts from the exact yield state plus its head
perturbation, so phi, phit and T jump there (1.7 mK at 60 m/s); that jump's thermal
energy is counted in E_p (:attr:`TwoWaveSolution.junction_heat`), and
E_c + E_p = Cv (T_bulk - T_head) holds along the composite to the ODE tolerance.

Relaxation time: Omega = muc / (rhos0 D^2 mut) is defined with a wave speed and a
two-wave structure has two, so it needs ``mut`` [s] or ``omega`` with the speed it
refers to (``omega_speed`` [m/s]); the precursor does not relax phit at all, the
plastic wave relaxes it with Omega_2 = muc / (rhos0 D2^2 mut)
(:func:`femhotspot.material.scaling.omega_from`), exactly as
:func:`femhotspot.solve_piston` does with the same mut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from ..config import BulkNumerics
from ..errors import InputError
from ..material.params import Material
from .bulk import BulkSolution, integrate_bulk
from .endstate import EndState, RootState, WaveState, end_state

__all__ = ["TwoWaveSolution", "integrate_two_wave", "precursor_end_state"]


def precursor_end_state(pre: WaveState, phi0: float, material: Material) -> EndState:
    """The end state of the precursor: the elastic wave at D_min that ends at the yield
    state (``pre``, from :func:`femhotspot.steady.endstate.yield_state`)."""
    root = RootState(phi=pre.phi, phit=pre.phit, rhos=pre.rhos, Ps=pre.Ps, P=pre.P,
                     up=pre.u, T_bulk=pre.T_bulk, branch="elastic")
    return EndState(D=pre.D, up=pre.u, phi0=phi0, phi=pre.phi, phit=pre.phit,
                    rhos=pre.rhos, Ps=pre.Ps, P=pre.P, T_bulk=pre.T_bulk,
                    regime="elastic", roots=(root,), D_min=pre.D,
                    Csonic=material.solid.ambient_sound_speed(), supersonic=False)


@dataclass(frozen=True)
class TwoWaveSolution:
    """Precursor and plastic wave on one axis (see the module docstring).

    The interface the grain march and :func:`femhotspot.solve` use of a
    :class:`~femhotspot.steady.bulk.BulkSolution`: ``xi``, ``thermal``, ``fields``,
    ``xi_reference`` / ``t_reference`` (the plastic wave's reference point, where phi
    completed 1 % of its rise from phi_y: the time and position of ignition are
    measured from the plastic wave's arrival), ``zone_length``.

    Attributes
    ----------
    precursor, plastic : BulkSolution
    end : EndState
        The two-wave end state (headline: the plastic wave and the final state).
    """

    precursor: BulkSolution
    plastic: BulkSolution
    end: EndState

    # -- the BulkSolution interface
    @property
    def material(self) -> Material:
        return self.precursor.material

    @property
    def scales(self):
        """The precursor's scales (the grain sphere is sized at the head)."""
        return self.precursor.scales

    supersonic = False

    @property
    def omega(self) -> float:
        """Omega of the plastic wave [-] (the precursor does not relax phit)."""
        return self.plastic.omega

    @property
    def nfev(self) -> int:
        return self.precursor.nfev + self.plastic.nfev

    @property
    def backend(self) -> str:
        return self.plastic.backend

    @property
    def head_perturbation(self) -> float:
        return self.precursor.head_perturbation

    @property
    def reference_fraction(self) -> float:
        return self.plastic.reference_fraction

    @property
    def xi_junction(self) -> float:
        """Where the precursor ends and the plastic wave begins [m] (< 0)."""
        return self.precursor.xi_end

    @property
    def t_junction(self) -> float:
        """Material time from the precursor's head to the junction [s]."""
        return float(self.precursor.thermal(np.array([self.xi_junction]))["t"][0])

    @cached_property
    def _offsets(self) -> dict[str, float]:
        """What the precursor accumulated by the junction: the plastic wave's
        cumulative fields start from it, E_p with the junction's heat
        (:attr:`junction_heat`) counted in."""
        f = self.precursor.fields(np.array([self.xi_junction]))
        w = self.precursor.fields()["E_compression_work"][-1]
        return {"xi": self.xi_junction, "t": float(f["t"][0]), "E_c": float(f["E_c"][0]),
                "E_p": float(f["E_p"][0]) + self.junction_heat,
                "E_compression_work": float(w)}

    @cached_property
    def junction_heat(self) -> float:
        """Cv (T_plastic head - T_precursor end) [J/kg], the thermal energy of the jump
        at the junction.

        The precursor's integration stops at ``bulk.end_tolerance`` of its rise, short
        of the yield state, and the plastic wave starts from the yield state plus its
        head perturbation: phi, phit and T jump there (by ~1.7 mK at 60 m/s), and the
        quadratures E_c and E_p of the two waves do not see it.  Counted here as
        thermal compression heat (E_p), so that E_c + E_p = Cv (T_bulk - T_head) holds
        along the composite as it does along one wave (it fell 2.48 J/kg short at
        60 m/s); the grain march, whose sources come from T_bulk, always deposited it
        (as compression heat in the step across the junction)."""
        Cv = self.material.solid.Cv
        T_pre = float(self.precursor.fields(np.array([self.xi_junction]))["T_bulk"][0])
        T_pla = float(self.plastic.fields(np.array([0.0]))["T_bulk"][0])
        return Cv * (T_pla - T_pre)

    @property
    def xi_yield(self) -> float:
        """The junction in L units of the precursor (as BulkSolution.xi_yield) [-]."""
        return self.xi_junction / self.precursor.scales.length

    @property
    def xi(self) -> np.ndarray:
        """The solvers' output points on the composite axis [m]."""
        return np.concatenate([self.precursor.xi, self.plastic.xi[1:] + self.xi_junction])

    @property
    def xi_end(self) -> float:
        return float(self.xi_junction + self.plastic.xi_end)

    def _split(self, xi):
        xs = np.atleast_1d(np.asarray(xi, float))
        on_pre = xs >= self.xi_junction
        return xs, on_pre

    def thermal(self, xi: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`BulkSolution.thermal` on the composite axis (t and E_c run on)."""
        xs, on_pre = self._split(xi)
        out: dict[str, np.ndarray] = {}
        parts = []
        if on_pre.any():
            parts.append((on_pre, self.precursor.thermal(xs[on_pre]), False))
        if (~on_pre).any():
            parts.append((~on_pre, self.plastic.thermal(xs[~on_pre] - self.xi_junction), True))
        for mask, d, later in parts:
            for k, v in d.items():
                if k not in out:
                    out[k] = np.empty(xs.size)
                out[k][mask] = v + (self._offsets.get(k, 0.0) if later else 0.0)
        return out

    def fields(self, xi: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """All bulk fields on the composite axis (default: the solvers' points)."""
        if xi is None:
            a = self.precursor.fields()
            b = {k: v[1:] for k, v in self.plastic.fields().items()}
        else:
            xs, on_pre = self._split(xi)
            a = self.precursor.fields(xs[on_pre]) if on_pre.any() else None
            b = (self.plastic.fields(xs[~on_pre] - self.xi_junction) if (~on_pre).any()
                 else None)
        off = self._offsets
        if b is not None:
            b = {k: v + off.get(k, 0.0) for k, v in b.items()}
        if a is None or b is None:
            return a if b is None else b
        return {k: np.concatenate([a[k], b[k]]) for k in a}

    @cached_property
    def xi_reference(self) -> float:
        """The plastic wave's reference point on the composite axis [m]."""
        return self.xi_junction + self.plastic.xi_reference

    @cached_property
    def t_reference(self) -> float:
        """Material time from the precursor's head to the plastic wave's reference [s]."""
        return self._offsets["t"] + self.plastic.t_reference

    def zone_length(self, fraction: float) -> float:
        """Distance from the precursor's head to where the plastic wave's phi completed
        ``fraction`` of its rise from phi_y [m]."""
        return -(self.xi_junction + self.plastic.xi_at(fraction))

    def precursor_length(self, fraction: float) -> float:
        """The precursor's own zone length: from its reference point (1 % of its rise
        from phi0 to phi_y) to ``fraction`` of it [m]."""
        return self.precursor.zone_length(fraction) + self.precursor.xi_reference


@lru_cache(maxsize=16)
def _precursor(state: WaveState, phi0: float, material: Material, numerics: BulkNumerics,
               backend: str) -> BulkSolution:
    """The precursor's integration: the same for every piston speed of a bed (it does
    not relax phit, so not even Omega enters), so it is kept (a frozen result)."""
    return integrate_bulk(phi0=phi0, material=material, omega=1.0, numerics=numerics,
                          end=precursor_end_state(state, phi0, material), backend=backend)


def integrate_two_wave(*, up: float | None = None, end: EndState | None = None,
                       phi0: float = 0.81, material: Material, omega: float,
                       numerics: BulkNumerics | None = None,
                       backend: str = "auto") -> TwoWaveSolution:
    """Integrate both waves of a two-wave structure.

    Parameters
    ----------
    up : float, optional
        Piston speed [m/s] in the two-wave regime (or give ``end``).
    end : EndState, optional
        The two-wave end state (:func:`femhotspot.steady.endstate.end_state`).
    phi0 : float
        Initial solid volume fraction [-].
    material : Material
    omega : float
        Omega of the plastic wave [-] (:func:`femhotspot.material.scaling.omega_from`
        makes it from mut or omega_speed).
    numerics : BulkNumerics, optional
        Settings of both integrations.

    Returns
    -------
    TwoWaveSolution
    """
    numerics = numerics or BulkNumerics()
    if end is None:
        end = end_state(up=up, phi0=phi0, material=material)
    if end.regime != "two-wave" or end.precursor is None:
        raise InputError(f"up = {end.up:g} m/s drives no two-wave structure (regime "
                         f"{end.regime!r})")
    pre = _precursor(end.precursor, phi0, material, numerics, backend)
    pla = integrate_bulk(phi0=phi0, material=material, omega=omega, numerics=numerics,
                         end=end, backend=backend, upstream=end.precursor)
    if not math.isfinite(pla.xi_end):  # pragma: no cover - integrate_bulk raises first
        raise InputError("the plastic wave did not reach its end state")
    return TwoWaveSolution(precursor=pre, plastic=pla, end=end)
