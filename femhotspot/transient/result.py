"""The piston run's result: :class:`PistonResult`, its snapshots and their analysis.

The analysis of a run of :func:`femhotspot.transient.solve_piston` lives here, apart
from the bed and its steppers: the fronts and the precursor, the plateau, the settled
hot spots (``T_peak`` beyond ``start_length``) and the ignition summaries
(``ignited``, ``t_ignition``, the developed ``ignition_delay``), with the rules that
keep them independent of the bed length and of numerical knobs (docs/validation.md),
the file format (``save`` / ``load``, damaged files refused) and the labelled arrays
(``to_xarray``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..material.params import HMX, Material

__all__ = ["PistonResult", "PISTON_UNITS"]


def _check_piston_file(arrays: dict, meta: dict, name: str) -> None:
    """Refuse a damaged PistonResult file on load, naming what is wrong (its arrays'
    shapes and values, its scalars' kinds), instead of a crash in summary() later."""
    from ..files import check_result_arrays, check_result_scalars

    state = ("t", "nc")
    check_result_arrays(name, arrays, {
        "t": (("t",), True, True), "m": (("nc",), True, True),
        **{k: (state, True, True) for k in ("x", "u", "phi", "phit", "rhos", "Ps", "P",
                                             "T_bulk")},
        **{k: (state, True, False) for k in ("T_grain_max", "T_peak_history",
                                             "reacted_max", "Pg", "Y", "burnt")},
        "t_ignition": (("nc",), False, False),
        "class_R0": (("classes",), True, False),
        "class_mass_fraction": (("classes",), True, False),
        "class_T_peak": (("classes", "nc"), True, False),
        "class_t_ignition": (("classes", "nc"), False, False),
        "fronts_history": (("fronts_rows", "steps"), False, False)})
    h = arrays.get("fronts_history")
    if h is not None and (h.shape[0] != 5 or not np.all(np.isfinite(h[[0, 1, 3]]))):
        raise InputError(f"{name} is damaged: its array 'fronts_history' must have 5 rows "
                         "(t, lead cell, lead x, burn cell, burn x) with finite times and "
                         "cells; re-run the case to recreate it")
    check_result_scalars(name, meta, {
        "energy_error": "real", "mass_error": "real", "seconds": "real", "mut": "real",
        "phi0": "real", "steps": "int", "reached_right": "bool", "info": "dict"})


#: Unit of every key of :meth:`PistonResult.summary` ("-" dimensionless, "" flags).
PISTON_UNITS = {"wave_speed": "m/s", "precursor_speed": "m/s", "phi_between": "-",
                "phi_plateau": "-", "Ps_plateau": "Pa", "energy_error": "-",
                "mass_error": "-", "ncells": "-", "steps": "-", "seconds": "s",
                "reached_right": "", "T_peak": "K", "T_peak_all": "K", "start_length": "m",
                "T_peak_startup": "K", "T_peak_parcels": "-", "T_peak_unsettled_max": "K",
                "T_peak_note": "",
                "heat_capacity": "",
                "ignited": "", "t_ignition": "s", "t_ignition_all": "s",
                "ignition_delay": "s", "ignition_delay_parcels": "-",
                "ignition_delay_note": "", "ignition_note": "",
                "m_ignition": "kg/m2", "x_ignition": "m", "x_ignition_all": "m",
                "reacted_max": "-",
                "ignition_criterion": "", "stopped_at_ignition": "",
                "kinetics": "", "rate_law": "",
                "ignition_threshold": "-", "detonated": "",
                "time_to_detonation": "s", "run_distance": "m", "detonation_speed": "m/s",
                "peak_pressure": "Pa", "detonation_note": ""}


@dataclass(frozen=True)
class PistonResult:
    """A transient piston run: snapshots of the bed (SI).

    Attributes
    ----------
    t : numpy.ndarray
        Snapshot times [s], shape (nt,).
    m : numpy.ndarray
        Lagrangian coordinate of the cell centres [kg/m2], shape (nc,).
    x, u : numpy.ndarray
        Cell-centre position [m] and velocity [m/s], shape (nt, nc).
    phi, phit, rhos, Ps, P, T_bulk : numpy.ndarray
        Fractions [-], solid density [kg/m3], solid and bed pressure [Pa], temperature
        [K], shape (nt, nc).
    energy_error, mass_error : float
        Largest relative departure, over all steps, of the bed's energy (internal +
        kinetic) from its initial value plus the piston's work (a check of the
        scheme), and of the mass [-] (zero by construction: Lagrangian cells keep their
        mass; reported, not a test of anything).
    steps : int
    seconds : float
    mut : float
        No-load relaxation time used [s].
    reached_right : bool
        Whether the disturbance reached the right end of the bed: in the last 5 % of the
        cells, the speed exceeds 1e-4 of the piston's largest, or phi departs from phi0
        by more than 1e-4 of its largest rise (``info["u_far"]`` [m/s], ``["phi_far"]``
        [-] hold the values found there).
    phi0 : float
    T_grain_max, T_peak_history : numpy.ndarray or None
        With a grain model: the hottest node of each cell's sphere, and each parcel's
        running maximum of it [K], shape (nt, nc).
    reacted_max : numpy.ndarray or None
        With reacting kinetics: the largest reacted fraction in each cell's sphere [-],
        shape (nt, nc).
    t_ignition : numpy.ndarray or None
        With reacting kinetics: the time each cell first reached reacted >= 0.5 [s]
        (NaN if it did not), shape (nc,).  For a bed of several grain sizes, the
        parcel's ignition by the distribution's rule (``GrainSizes.ignition_fraction``;
        by default its first class to ignite), and ``T_grain_max``,
        ``T_peak_history`` are the hottest class's.
    class_R0, class_mass_fraction : numpy.ndarray or None
        For a bed of several grain sizes (``grain.R0`` a GrainSizes): the class radii
        [m] and mass fractions [-], shape (ncl,).
    class_T_peak, class_t_ignition : numpy.ndarray or None
        Each class's peak grain temperature [K] and (reacting) ignition time [s] in
        every parcel, shape (ncl, nc).
    Pg, Y : numpy.ndarray or None
        With a gas phase (``solve_piston(..., gas=GasPhase(...))``): the pore gas's
        pressure [Pa] and its mass fraction of the mixture [-], shape (nt, nc); then
        ``P`` is the mixture's pressure phi Ps + (1 - phi) Pg and ``m`` counts the
        mixture's mass.
    burnt : numpy.ndarray or None
        With a gas phase: the burnt fraction of each cell's initial solid [-] (the hot
        spots' reacted mass and the surface burn, :mod:`femhotspot.transient.gas`),
        shape (nt, nc); 1 where the solid is gone.
    fronts_history : numpy.ndarray or None
        With a gas phase: the lead front and the burn front after every step
        (:func:`femhotspot.transient.detonation.state_fronts`), shape (5, steps + 1):
        the time [s], the lead front's cell (-1: none) and position [m], the burn
        front's cell and position [m] (NaN where none).  The run's end
        (``summary()["run_distance"]``, ``"time_to_detonation"``) is read off it, so
        that it does not depend on the snapshots' spacing.
    """

    t: np.ndarray
    m: np.ndarray
    x: np.ndarray
    u: np.ndarray
    phi: np.ndarray
    phit: np.ndarray
    rhos: np.ndarray
    Ps: np.ndarray
    P: np.ndarray
    T_bulk: np.ndarray
    energy_error: float
    mass_error: float
    steps: int
    seconds: float
    mut: float
    reached_right: bool
    phi0: float
    T_grain_max: np.ndarray | None = None
    T_peak_history: np.ndarray | None = None
    reacted_max: np.ndarray | None = None
    t_ignition: np.ndarray | None = None
    class_R0: np.ndarray | None = None
    class_mass_fraction: np.ndarray | None = None
    class_T_peak: np.ndarray | None = None
    class_t_ignition: np.ndarray | None = None
    Pg: np.ndarray | None = None
    Y: np.ndarray | None = None
    burnt: np.ndarray | None = None
    fronts_history: np.ndarray | None = None
    info: dict = field(default_factory=dict, repr=False)

    def save(self, path) -> None:
        """Write a lossless ``.npz`` (atomically): every array and the metadata.

        ``path`` is a file name or a writable binary file object (a sweep packs results
        into bytes with ``io.BytesIO``)."""
        from ..files import save_result_npz

        save_result_npz(self, path, "femhotspot.PistonResult")

    @classmethod
    def load(cls, path) -> PistonResult:
        """Read a result written by :meth:`save`; a damaged file is an InputError."""
        import dataclasses

        from ..files import read_result_npz

        arrays, meta, name = read_result_npz(path, "femhotspot.PistonResult")
        _check_piston_file(arrays, meta, name)
        kw = {}
        for f in dataclasses.fields(cls):
            if f.name in arrays:
                kw[f.name] = arrays[f.name]
            elif f.name in meta:
                kw[f.name] = meta[f.name]
        try:
            return cls(**kw)
        except TypeError as exc:
            raise InputError(f"{name} is damaged: {exc}; re-run the case to recreate "
                             "it") from None

    def front(self, k: int, level: float = 0.5) -> float:
        """Eulerian position [m] of the last compaction front in snapshot k: where phi
        crosses phi0 + level (phi_plateau - phi0), from the piston side."""
        phi = self.phi[k]
        plateau = self._plateau(k)
        target = self.phi0 + level * (plateau - self.phi0)
        above = np.nonzero(phi >= target)[0]
        if above.size == 0:
            return math.nan
        i = int(above[-1])
        if i + 1 >= phi.size:
            return float(self.x[k, i])
        x0, x1, p0, p1 = self.x[k, i], self.x[k, i + 1], phi[i], phi[i + 1]
        return float(x0 + (target - p0) * (x1 - x0) / (p1 - p0))

    def _plateau_cells(self, k: int) -> np.ndarray:
        """The plateau behind the last front: compacted cells (phi above 90 % of its
        rise), without the first third of them next to the piston, where the start
        leaves its entropy mark (the Lagrangian "wall heating")."""
        phi = self.phi[k]
        idx = np.nonzero(phi > self.phi0 + 0.9 * (phi.max() - self.phi0))[0]
        if idx.size >= 3:
            idx = idx[idx.size // 3:]
        return idx

    def _plateau(self, k: int) -> float:
        """phi of the plateau behind the front (median over :meth:`_plateau_cells`)."""
        idx = self._plateau_cells(k)
        return float(np.median(self.phi[k][idx])) if idx.size else float(self.phi[k].max())

    def precursor(self, k: int) -> tuple[float, float] | None:
        """(position [m], phi of the yield state [-]) of a precursor ahead of the last
        front in snapshot k, or None when there is none.

        A precursor of the two-wave structure carries the bed to the yield state
        phi_y (:func:`femhotspot.yield_state`, stored by :func:`solve_piston` in
        ``info["phi_yield"]``); there is one when, ahead of the last front, phi rises to
        at least 90 % of phi_y - phi0 while the last wave's plateau lies above phi_y, and
        the bed between the two fronts sits at the yield state (within a quarter of
        phi_y - phi0, on at least 30 % and 5 of the cells between them: the toe of a
        single wave only passes through it).  Its front is where phi crosses
        phi0 + (phi_y - phi0) / 2, from the far side.
        """
        phi_y = self.info.get("phi_yield")
        xf = self.front(k)
        if phi_y is None or not math.isfinite(xf) or self._plateau(k) <= phi_y:
            return None
        x, phi = self.x[k], self.phi[k]
        ahead = x > xf
        if not np.any(ahead & (phi >= self.phi0 + 0.9 * (phi_y - self.phi0))):
            return None
        target = self.phi0 + 0.5 * (phi_y - self.phi0)
        above = np.nonzero(ahead & (phi >= target))[0]
        i = int(above[-1])
        if i + 1 >= phi.size:
            xp = float(x[i])
        else:
            x0, x1, p0, p1 = x[i], x[i + 1], phi[i], phi[i + 1]
            xp = float(x0 + (target - p0) * (x1 - x0) / (p1 - p0))
        # a precursor stands apart: between it and the last front the bed sits at the
        # yield state.  The toe of a single wave also rises past phi_y ahead of its
        # front (at 300 m/s it was taken for a 1474 m/s "precursor"), but only in
        # passing, on a few cells
        between = (x > xf) & (x < xp)
        at_yield = between & (np.abs(phi - phi_y) < 0.25 * (phi_y - self.phi0))
        if at_yield.sum() < max(5, 0.3 * between.sum()):
            return None
        return xp, float(phi_y)

    def to_xarray(self):
        """The run as an :class:`xarray.Dataset` (needs xarray: ``femhotspot[data]``).

        Snapshots on (``t`` [s], ``m`` [kg/m2], the Lagrangian mass coordinate of the
        cells): ``x, u, phi, phit, rhos, Ps, P, T_bulk`` and, with grains,
        ``T_grain_max, T_peak_history`` (``reacted_max``, and ``t_ignition`` on ``m``,
        when reacting); every variable with its ``units``; the summary's numbers as
        0-d variables with their units (``reacted_max_summary`` beside the array
        ``reacted_max``), its words and flags as attributes, all of it as JSON
        (``summary_json``).  :func:`femhotspot.files.write_netcdf` writes a netCDF file.
        """
        import json

        from ..files import optional_module, summary_dataset_parts

        xr = optional_module("xarray")
        # CF / UDUNITS spell a dimensionless unit "1" (the tables' "-")
        units = {"x": "m", "u": "m/s", "phi": "1", "phit": "1", "rhos": "kg/m3",
                 "Ps": "Pa", "P": "Pa", "T_bulk": "K", "T_grain_max": "K",
                 "T_peak_history": "K", "reacted_max": "1", "Pg": "Pa", "Y": "1", "burnt": "1"}
        data = {k: (("t", "m"), np.asarray(getattr(self, k)), {"units": u})
                for k, u in units.items() if getattr(self, k) is not None}
        if self.t_ignition is not None:
            data["t_ignition"] = ("m", np.asarray(self.t_ignition), {"units": "s"})
        s = self.summary()
        coords = {"t": ("t", self.t, {"units": "s"}),
                  "m": ("m", self.m, {"units": "kg/m2",
                                      "long_name": "Lagrangian mass coordinate"})}
        scalars, attrs = summary_dataset_parts(
            {**s, "mut": self.mut, "phi0": self.phi0},
            {**PISTON_UNITS, "mut": "s", "phi0": "-"}, {**coords, **data})
        data.update(scalars)
        attrs["summary_json"] = json.dumps(s, default=str)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def steady_check(self, material: Material | str = HMX, tol: float = 0.02) -> list[str]:
        """Notes where the run's measured wave speeds are not yet the steady ones.

        Behind a constant piston the waves settle to the steady solutions of
        :func:`femhotspot.end_state`: one wave at D, or a precursor at D_min and a
        plastic wave at the two-wave structure's D.  A run too short for that (the
        fronts have not separated, or the precursor still carries the start-up) reports
        speeds that are not those of the waves; each speed more than ``tol`` [-] from its
        steady value gets a note saying so.  No notes for a varying piston history (no
        steady state to compare with) or a piston at rest.

        Parameters
        ----------
        material : Material or str
            The run's material (its end states are the reference).
        tol : float
            Relative tolerance [-] (default 2 %).
        """
        from ..steady.endstate import end_state

        up_max, up_end = self.info.get("up_max"), self.info.get("up_end")
        if not up_max or up_end is None or not math.isclose(up_max, up_end, rel_tol=1e-9):
            return []
        s = self.summary()
        es = end_state(up=up_end, phi0=self.phi0, material=material)
        pairs = [("wave speed", s["wave_speed"], es.D if es.plastic is None
                  else es.plastic.D)]
        if es.precursor is not None:
            pairs.append(("precursor", s["precursor_speed"], es.precursor.D))
        notes = []
        for name, got, want in pairs:
            if got is None:
                if name == "precursor":
                    notes.append(f"no precursor has separated yet (steady: {want:.2f} "
                                 "m/s); run longer")
                continue
            dev = got / want - 1.0
            if abs(dev) > tol:
                notes.append(
                    f"the {name} runs at {got:.2f} m/s, {100 * dev:+.1f} % from its steady "
                    f"value {want:.2f} m/s: the waves have not settled into their steady "
                    f"forms after {1e6 * self.t[-1]:.3g} us; run longer (with a longer bed)")
        return notes

    def __repr__(self) -> str:
        """One screen: the run, its waves and, with grains, the hot spots."""
        s = self.summary()

        def f(v, fmt):
            return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) \
                else format(v, fmt)

        lines = [f"PistonResult: {self.t.size} snapshots to t = {1e6 * self.t[-1]:.4g} us, "
                 f"{s['ncells']} cells, {s['steps']} steps, phi0 = {self.phi0:g}",
                 f"  wave {f(s['wave_speed'], '.2f')} m/s, precursor "
                 f"{f(s['precursor_speed'], '.2f')} m/s, plateau phi "
                 f"{f(s['phi_plateau'], '.5f')}, Ps {f(s['Ps_plateau'], '.4g')} Pa, "
                 f"energy error {s['energy_error']:.1e}"]
        if self.T_peak_history is not None:
            lines.append(f"  hot spots: T_peak {f(s['T_peak'], '.2f')} K beyond the start-up "
                         f"(all parcels: {f(s.get('T_peak_all'), '.2f')} K)")
        if s.get("ignited") is not None:
            lines.append(f"  ignition ({s.get('ignition_criterion')}): "
                         + (f"at {1e9 * s['t_ignition']:.4g} ns" if s["ignited"] else "none"))
        return "\n".join(lines)

    def summary(self) -> dict[str, Any]:
        """``wave_speed`` [m/s] (least-squares slope of the last front over the last half
        of the run; None when the piston is at rest at the end: no wave is driven then),
        ``precursor_speed`` [m/s] (the same for a precursor ahead of it,
        see :meth:`precursor`; None for a single wave), ``phi_between`` [-] (the median
        phi between the two fronts, which the yield state should match; None for a
        single wave), ``phi_plateau`` [-], ``Ps_plateau`` [Pa], ``energy_error``,
        ``mass_error`` [-], ``ncells``, ``steps`` [-], ``seconds`` [s]; with a gas phase
        the run to detonation (:func:`.detonation.run_to_detonation`): ``detonated``,
        ``time_to_detonation`` [s], ``run_distance`` [m], ``detonation_speed`` [m/s],
        ``peak_pressure`` [Pa], ``detonation_note``."""
        nt = self.t.size
        ks = range(nt // 2, nt)
        xs = np.array([self.front(k) for k in ks])
        ts = self.t[nt // 2:]
        ok = np.isfinite(xs)
        speed = float(np.polyfit(ts[ok], xs[ok], 1)[0]) if ok.sum() >= 2 else math.nan
        up_max, up_end = self.info.get("up_max"), self.info.get("up_end")
        if up_max and up_end is not None and up_end < 0.01 * up_max:
            # a piston at rest drives no wave: a front fitted to a decaying, released
            # bed has no steady speed (it even ran backwards, -345 m/s)
            speed = None
        pre = [self.precursor(k) for k in ks]
        pok = np.array([p is not None for p in pre])
        pspeed = phi_pre = None
        if pok.sum() >= max(2, pok.size // 2) and pre[-1] is not None:
            px = np.array([p[0] for p in pre if p is not None])
            pspeed = float(np.polyfit(ts[pok], px, 1)[0])
            x = self.x[-1]
            between = (x > self.front(nt - 1)) & (x < pre[-1][0])
            phi_pre = float(np.median(self.phi[-1][between])) if between.any() else None
        k = nt - 1
        idx = self._plateau_cells(k)
        return {"wave_speed": speed, "precursor_speed": pspeed, "phi_between": phi_pre,
                "phi_plateau": self._plateau(k),
                "Ps_plateau": float(np.median(self.Ps[k][idx])) if idx.size else math.nan,
                "energy_error": self.energy_error, "mass_error": self.mass_error,
                "ncells": int(self.m.size), "steps": self.steps, "seconds": self.seconds,
                "reached_right": self.reached_right,
                **self._hot_spots(), **self._detonation()}

    def _detonation(self) -> dict[str, Any]:
        """The run to detonation (:mod:`.detonation`) of a run with a gas phase."""
        if self.burnt is None:
            return {}
        from .detonation import run_to_detonation

        return run_to_detonation(self)

    def _formed(self) -> np.ndarray:
        """Parcels past the start's mark: initial position >= ``info["start_length"]``
        (every parcel when that length is unknown, ``start_length`` None; none in a bed
        shorter than it)."""
        x0 = self._x0()
        L0 = self.info.get("start_length")
        return x0 >= L0 if L0 is not None else np.ones(x0.size, bool)

    def _x0(self) -> np.ndarray:
        """Where each parcel started [m], from the piston's start."""
        return self.m / (self.phi0 * self._rhos0())

    def _rhos0(self) -> float:
        return float(self.info.get("rhos0", HMX.solid.rhos0))

    def _short_note(self, what: str) -> str:
        """Why ``what`` is None: no parcel past start_length qualifies."""
        L0 = self.info.get("start_length")
        x_end = float(self._x0()[-1] + 0.5 * (self._x0()[-1] - self._x0()[-2])) \
            if self.m.size > 1 else 0.0
        if L0 is not None and x_end <= L0:
            return (f"the bed ({1e3 * x_end:.3g} mm) is no longer than start_length = "
                    f"{1e3 * L0:.3g} mm, the steady zone within which the impulsive start "
                    f"marks the parcels: every parcel carries the start-up, so {what} "
                    "has no developed value; use a longer bed (and t_end)")
        return ("no parcel that started beyond start_length"
                + (f" = {1e3 * L0:.3g} mm" if L0 is not None else "")
                + f" qualifies yet: the run is too short for a developed {what}; run "
                "longer (t_end), with a bed long enough for it")

    def _hot_spots(self) -> dict[str, Any]:
        """The hot-spot keys of :meth:`summary` and the ignition keys.

        ``T_peak`` [K]: what the steady wave predicts, the peak grain temperature of the
        settled plateau parcels: those that started beyond ``start_length``
        (:func:`_start_length`) and sit on the final plateau (phi past 99.9 % of its
        rise), the median over the outer half of them (the start-up's mark decays with
        distance: at 60 m/s, two waves, the parcels at 13 mm are 1.4 % above the steady
        peak, those at 20 mm 0.5 %).  ``T_peak_startup`` [K]: the largest over
        the parcels within start_length (the "wall heating" of the impulsive start;
        every parcel when the bed is no longer than start_length); ``T_peak_all`` [K]:
        over all.  ``T_peak_parcels`` [-]: how many parcels the median is over.  Without
        two settled parcels past start_length (a run too short for its start, or a bed
        shorter than it) ``T_peak`` is None, ``T_peak_note`` says why and
        ``T_peak_unsettled_max`` [K] is the largest over the parcels past start_length
        (None when there are none).
        """
        if self.T_peak_history is None:
            return {"T_peak": None, **self._ignition()}
        last = self.T_peak_history[-1]
        keep = self._formed()
        phi = self.phi[-1]
        settled = keep & (phi >= self.phi0 + 0.999 * (self._plateau(self.t.size - 1)
                                                        - self.phi0))
        idx = np.nonzero(settled)[0]
        note = None
        if idx.size >= 2:
            outer = idx[idx.size // 2:]
            peak, n = float(np.median(last[outer])), int(outer.size)
        else:
            # no parcel past start_length has settled: the largest over them would be
            # a precursor's or a half-compacted parcel's, not the steady hot spot
            outer = np.zeros(0, int)
            peak, n = None, 0
            note = self._short_note("hot spot (T_peak)") + (
                " (T_peak_unsettled_max is the largest over those parcels so far)"
                if keep.any() else "")
        start = ~keep
        classes = {}
        if self.class_T_peak is not None:
            # each class over the same parcels as the bed's T_peak
            ct = self.class_T_peak[:, outer]
            classes = {"classes": int(self.class_R0.size),
                       "class_R0": [float(r) for r in self.class_R0],
                       "class_mass_fraction": [float(w) for w in self.class_mass_fraction],
                       "class_T_peak": ([float(v) for v in np.median(ct, axis=1)] if n
                                        else [None] * int(self.class_R0.size))}
            if self.class_t_ignition is not None:
                classes.update(self._class_ignition(keep))
        if note is not None:
            classes["T_peak_note"] = note
            classes["T_peak_unsettled_max"] = float(np.max(last[keep])) if keep.any() \
                else None
        return {"T_peak": peak, "T_peak_parcels": n, **classes,
                "T_peak_startup": float(np.max(last[start])) if start.any() else None,
                "T_peak_all": float(np.max(last)),
                "start_length": self.info.get("start_length"),
                "heat_capacity": self.info.get("heat_capacity", "constant"),
                **self._ignition()}

    def _class_ignition(self, keep: np.ndarray) -> dict[str, Any]:
        """``ignited_mass_fraction`` [-]: of the grain mass in the developed parcels the
        wave has passed (past start_length and reached by the reference level,
        :meth:`_arrivals`), the share that ignited, each class by its mass fraction
        (None when the wave has passed no developed parcel: a fraction of the bed's
        untouched mass would fall as the bed grows); ``class_ignited``."""
        passed = keep & np.isfinite(self._arrivals())
        lit = np.isfinite(self.class_t_ignition[:, passed])
        dm = np.gradient(self.m)[passed]
        frac = (float(np.sum(self.class_mass_fraction[:, None] * lit * dm) / np.sum(dm))
                if passed.any() else None)
        return {"ignited_mass_fraction": frac,
                "class_ignited": [bool(v) for v in
                                  np.isfinite(self.class_t_ignition[:, keep]).any(axis=1)]}

    def _arrival_level(self) -> float:
        """phi of the heating wave's reference point: 1 % of the rise
        (``BulkNumerics.reference_fraction``) from phi0, or from the yield state behind
        a precursor (the plastic wave's, as the steady two-wave structure measures it)."""
        from ..config import BulkNumerics

        k = self.t.size - 1
        plateau = self._plateau(k)
        start = self.phi0
        phi_y = self.info.get("phi_yield")
        if phi_y is not None and plateau > phi_y and self.precursor(k) is not None:
            start = phi_y
        return start + BulkNumerics().reference_fraction * (plateau - start)

    def _arrivals(self) -> np.ndarray:
        """When the heating wave's reference point (:meth:`_arrival_level`) reached each
        parcel [s]; NaN where it never did, shape (nc,).

        Interpolated in space, then in time: in each snapshot the reference point's
        Lagrangian position (the outermost crossing of the level, linear between
        cells), and each parcel's arrival from that path, linear between snapshots.  A
        parcel's own phi(t) rises steeply and not linearly through the level, so
        interpolating it between snapshots put the arrival up to ~1 ns off at 22 ns
        spacing, in the ignition delay's noise; the path of a steady wave is a
        straight line, which the linear interpolation follows."""
        level = self._arrival_level()
        past = self.phi >= level
        n = self.m.size
        hit = past.any(axis=1)
        last = n - 1 - np.argmax(past[:, ::-1], axis=1)       # outermost cell past it
        m_ref = np.full(self.t.size, np.nan)
        k = np.nonzero(hit)[0]
        i = last[k]
        inner = i + 1 < n
        ki, ii = k[inner], i[inner]
        p0, p1 = self.phi[ki, ii], self.phi[ki, ii + 1]
        f = np.clip((level - p0) / np.where(p1 != p0, p1 - p0, 1.0), 0.0, 1.0)
        m_ref[ki] = self.m[ii] + f * (self.m[ii + 1] - self.m[ii])
        m_ref[k[~inner]] = self.m[-1]
        out = np.full(n, np.nan)
        ok = np.isfinite(m_ref)
        if not ok.any():
            return out
        t_ok, path = self.t[ok], np.maximum.accumulate(m_ref[ok])
        # the path before the first snapshot that shows it: from the piston at t = 0
        # (when the run's first stored state already has it, the first parcels' arrival
        # is the start)
        if t_ok[0] > self.t[0]:
            t_ok, path = np.r_[self.t[0], t_ok], np.r_[0.0, path]
        reached = self.m <= path[-1]
        # where the path stood still, a parcel there was reached when it first got there
        uniq, first = np.unique(path, return_index=True)
        out[reached] = np.interp(self.m[reached], uniq, t_ok[first])
        return out

    def _arrival(self, i: int) -> float | None:
        """:meth:`_arrivals` of parcel ``i`` [s], None if the wave never reached it."""
        a = float(self._arrivals()[i])
        return a if math.isfinite(a) else None

    #: The developed ignition delay: the ignited developed parcels within this share
    #: of start_length of the outermost one must agree within DELAY_RTOL [-].
    DELAY_WINDOW = 0.25
    DELAY_RTOL = 0.01

    def _delay(self, t_ign: np.ndarray, arrive: np.ndarray) -> tuple[float | None,
                                                                        str | None, int]:
        """``(ignition_delay [s], note, parcels)``: the median delay (ignition less the
        reference point's arrival) of the outermost ignited developed parcels.

        The start-up's heat shortens the delay of the parcels near start_length and
        decays slowly with distance (500 m/s, FE P1 nr 10: 72 ns at 1.08 mm, 90.4 ns at
        1.62 mm, 94.2 ns at 2.01 mm, 95.1 ns from 2.3 mm on), so no fixed distance
        makes a parcel's delay developed.  The rule looks at the data instead: the
        ignited parcels within ``DELAY_WINDOW`` start_length of the outermost one (at
        least three) must agree within ``DELAY_RTOL``; then their median is the delay.
        Otherwise it is None, with a note giving the outermost delay and the change
        across the window (a run stopped at its first ignition has one such parcel)."""
        lit = np.nonzero(np.isfinite(t_ign) & np.isfinite(arrive))[0]
        if lit.size == 0:
            return None, None, 0
        x0 = self._x0()
        L0 = self.info.get("start_length") or 0.0
        w = max(self.DELAY_WINDOW * L0, 2.5 * float(x0[1] - x0[0]) if x0.size > 1 else 0.0)
        win = lit[x0[lit] >= x0[lit[-1]] - w]
        d = t_ign[win] - arrive[win]
        if win.size < 3:
            return None, (f"{win.size} developed parcel(s) ignited (outermost delay "
                          f"{1e9 * d[-1]:.4g} ns): too few to tell a developed delay from "
                          "the start-up's shorter one; run on past the first ignition "
                          "(without stop_at_ignition) with a longer t_end"), int(win.size)
        mid = float(np.median(d))
        change = float(d.max() - d.min()) / mid
        if change > self.DELAY_RTOL:
            return None, (f"the ignition delay still changes along the bed "
                          f"({1e9 * d.min():.4g} to {1e9 * d.max():.4g} ns over the "
                          f"outermost {1e3 * w:.3g} mm, {100 * change:.2g} % > "
                          f"{100 * self.DELAY_RTOL:g} %): the parcels still carry the "
                          "start-up's heat; run longer (t_end) with a longer bed"), \
                int(win.size)
        return mid, None, int(win.size)

    def _ignition(self) -> dict[str, Any]:
        """``ignited``, ``t_ignition`` [s] (first cell), ``m_ignition`` [kg/m2] (its
        Lagrangian coordinate), ``x_ignition`` [m] (where that parcel started: the run
        distance from the piston's start), ``reacted_max`` [-], ``ignition_criterion`` and
        ``ignition_threshold`` ([-]; [K] for runaway), ``stopped_at_ignition`` -- with
        reacting kinetics only.  Only developed parcels count, those that started beyond
        ``start_length`` (``t_ignition_all`` [s] and ``x_ignition_all`` [m] count every
        parcel, the start-up's too: what an experiment that times from impact would see
        first).  ``ignited`` is None (and ``ignition_note`` says why) while the wave has
        passed no developed parcel: neither yes nor no is known then.

        ``ignition_delay`` [s]: a developed parcel's ignition time less the time the
        heating wave's reference point reached it (:meth:`_arrivals`), which the steady
        wave's ``t_ignition`` (measured from that point) predicts; the median over the
        outermost ignited parcels once they agree (:meth:`_delay`), else None with
        ``ignition_delay_note``; ``ignition_delay_parcels`` [-] counts them."""
        if self.t_ignition is None:
            return {}
        formed = self._formed()
        arrive = self._arrivals()
        reached = formed & np.isfinite(arrive)
        t_ign = np.where(formed, self.t_ignition, np.nan)
        ok = np.isfinite(t_ign)
        i = int(np.nanargmin(t_ign)) if ok.any() else None
        every = np.isfinite(self.t_ignition)
        j = int(np.nanargmin(self.t_ignition)) if every.any() else None
        x0 = self._x0()
        out: dict[str, Any] = {}
        ignited: bool | None = bool(ok.any())
        if not ok.any() and not reached.any():
            ignited = None
            out["ignition_note"] = self._short_note("ignition")
        delay, dnote, dn = self._delay(t_ign, arrive)
        if dnote is not None:
            out["ignition_delay_note"] = dnote
        return {"ignited": ignited,
                "ignition_delay": delay,
                "ignition_delay_parcels": dn,
                "t_ignition": float(t_ign[i]) if i is not None else None,
                "t_ignition_all": (float(np.nanmin(self.t_ignition)) if every.any()
                                   else None),
                "m_ignition": float(self.m[i]) if i is not None else None,
                # the run distance: where the igniting parcel started, from the piston
                "x_ignition": float(x0[i]) if i is not None else None,
                "x_ignition_all": float(x0[j]) if j is not None else None,
                "reacted_max": float(np.max(self.reacted_max)),
                "ignition_criterion": self.info.get("ignition_criterion", "local"),
                "ignition_threshold": self.info.get("ignition_threshold", 0.5),
                "kinetics": self.info.get("kinetics"),
                "rate_law": self.info.get("rate_law"),
                "stopped_at_ignition": bool(self.info.get("stopped_at_ignition", False)),
                **out}
