"""The piston solver's controller: output times and snapshots, the progress bar and the
pace warning, the energy account, and the stops (the end time, ``stop_at_ignition``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError, NumericalError
from .boundary import (
    VELOCITY,
    check_end_value,
)
from .detonation import state_fronts


def step_limit(ncells: int) -> int:
    """The step budget of a run of ``ncells`` cells (a bound on its cost)."""
    return 50_000_000 // max(1, ncells // 100)


class Controller:
    """The time loop of a piston run: output times, snapshots, the progress bar, the
    energy account and the stops (PyClaw's controller).

    :func:`solve_piston` checks the input and sets up the state (``Bed``, the
    grains) and the solver (a stepper: ``step(dt, ...)`` and ``cfl_dt()``); the
    controller advances them to ``t_end`` and keeps what the result needs.
    """

    KEYS = ("x", "u", "phi", "phit", "rhos", "Ps", "P", "T_bulk", "T_grain_max",
            "T_peak_history", "reacted_max", "Pg", "Y", "burnt")

    def __init__(self, bed, hs, history, t_end, snapshots, progress, stop_at_ignition,
                 watch, right, up_max: float | None = None):
        self.bed, self.hs, self.history, self.right = bed, hs, history, right
        # with a gas phase the lead and burn fronts after every step (detonation.py):
        # the run to detonation is read off them, not off the snapshots' spacing
        self.fronts: list | None = None
        if bed.gas is not None and up_max is not None:
            self.fronts, self.up_max = [], float(up_max)
        self.t_end = t_end
        self.out_t = np.linspace(0.0, t_end, snapshots)
        self.store: dict[str, list] = {k: [] for k in self.KEYS}
        self.progress = progress
        self.stop_at_ignition, self.watch = stop_at_ignition, watch
        self.mass0 = float(bed.dm.sum())
        self.work = self.E0 = self.err = self.t = 0.0
        self.steps = 0
        self.stopped = False
        self.stepper = None

    def record_fronts(self) -> None:
        """Append the present time and the bed's lead and burn fronts to ``fronts``."""
        bed = self.bed
        self.fronts.append((self.t, *state_fronts(0.5 * (bed.x[1:] + bed.x[:-1]),
                                                  0.5 * (bed.u[1:] + bed.u[:-1]),
                                                  bed.burnt, self.up_max)))

    def snapshot(self) -> None:
        """Store the bed's state (and its grains') at the present time."""
        bed, hs, store = self.bed, self.hs, self.store
        rhos, _, Ps, T, P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
        if bed.gas is not None:
            store["Pg"].append(bed.gas_pressure(bed.v, bed.phi, bed.eg))
            store["Y"].append(bed.Y.copy())
            store["burnt"].append(bed.burnt.copy())
        store["x"].append(0.5 * (bed.x[1:] + bed.x[:-1]))
        store["u"].append(0.5 * (bed.u[1:] + bed.u[:-1]))
        store["phi"].append(bed.phi.copy())
        store["phit"].append(bed.phit.copy())
        store["rhos"].append(rhos)
        store["Ps"].append(Ps)
        store["P"].append(P)
        store["T_bulk"].append(T)
        if hs is not None:
            store["T_grain_max"].append(hs.T_max.copy())
            store["T_peak_history"].append(hs.T_peak.copy())
            if hs.reacting:
                store["reacted_max"].append(hs.reacted_max())

    def run(self, make_stepper, strang: bool) -> None:
        """Advance from rest at t = 0 to the last output time (or to the ignition that
        stops a ``stop_at_ignition`` run)."""
        bed, out_t = self.bed, self.out_t
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=round(self.t_end * 1e9), desc="piston", unit="ns",
                       leave=False, delay=1.0)
        stepper = self._start(make_stepper)
        self._T_prev = np.full(bed.phi.size, bed.s.Ts0)
        max_steps = step_limit(bed.phi.size)
        pace = _Pace(self)
        k_out = 1
        pending = 0.0       # relaxation time [s] owed to the bed (merged Strang halves)
        t = 0.0
        while k_out < out_t.size:
            try:
                dt = min(stepper.cfl_dt(), out_t[k_out] - t)
            except NumericalError as exc:
                raise NumericalError(f"{exc} (at t = {t:.6g} s, step {self.steps})") from None
            if bed.gas is not None:
                dt = min(dt, bed.burn_dt())
            if not (dt > 0.0 and math.isfinite(dt)):
                raise NumericalError(f"the time step collapsed at t = {t:.6g} s (step "
                                     f"{self.steps})")
            due = t + dt >= out_t[k_out] * (1 - 1e-14)
            relax_after = not strang or due
            rv = self._right_value(t, dt)
            try:
                dwork, dEc, rb, Tb = stepper.step(dt, pending, relax_after,
                                                  self.history(t + dt), rv)
            except NumericalError as exc:
                raise NumericalError(f"{exc} (at t = {t:.6g} s, step {self.steps})") from None
            self.work += dwork
            pending = 0.0 if relax_after else 0.5 * dt
            t += dt
            self.t = t
            self.steps += 1
            self._account(stepper, dt, dEc, rb, Tb, due, t)
            if bar is not None:
                bar.update(round(t * 1e9) - bar.n)
            if due:
                self.snapshot()
                k_out += 1
                if self.stop_at_ignition and bool(np.isfinite(
                        self.hs.t_ignition[self.watch]).any()):
                    # the grains are synchronised at a snapshot (force=due): the stop
                    # leaves a whole, consistent state, the relaxation's half-steps paid
                    self.stopped = True
                    self.out_t = out_t[:k_out]
                    break
            if self.steps > max_steps:
                raise NumericalError(f"the run needs more than {max_steps} steps; shorten "
                                     "t_end or coarsen")
            pace.watch(t, dt)
        if bar is not None:
            bar.close()

    def _start(self, make_stepper):
        """The state at t = 0 (the piston's and a prescribed end's impulsive start, the
        energy a gas starts with, the first snapshot) and the stepper."""
        bed = self.bed
        bed.u[0] = self.history(0.0)
        if self.right.kind == VELOCITY:
            # a prescribed end starts impulsively, as the piston does
            bed.u[-1] = self._right_value(0.0, 0.0)
        # an impulsive start moves the end nodes
        self.E0 = float(0.5 * bed.mnode[0] * bed.u[0] ** 2
                        + 0.5 * bed.mnode[-1] * bed.u[-1] ** 2)
        if bed.gas is not None:
            # a gas at a pressure starts with energy in it (and the solid at that pressure)
            self.E0 += bed.internal_energy()
        self.snapshot()
        if self.fronts is not None:
            self.record_fronts()
        stepper = self.stepper = make_stepper()
        stepper.piston[1] = bed.u[0]    # the piston's speed at t = 0, in contact with the face
        hs = self.hs
        self._burning = bed.gas is not None and hs is not None and hs.reacting
        if self._burning and bed.gas.burn is not None:
            # the ignited grains' surfaces burn inside the step, around its relaxations
            # (NumpyStepper.burn: a symmetric split); the parcels that have ignited so
            # far burn
            def surface(tau: float) -> None:
                bed.burn(tau, None, bed.ignited)

            stepper.burn = surface
        return stepper

    def _account(self, stepper, dt, dEc, rb, Tb, due, t) -> None:
        """After a step: the grains' heating and the burn's mass transfer, the fronts,
        and the energy ledger's largest error so far."""
        bed, hs = self.bed, self.hs
        E = stepper.energy
        if hs is not None:
            if bed.gas is not None and hs.reacting:
                # a burning parcel's hot spot has given way to its surface burn: its
                # sphere takes its heating uniformly (the ledger keeps the total)
                dEc = np.where(np.isfinite(hs.t_ignition), 0.0, dEc)
            hs.add(dt, dEc, Tb - self._T_prev, rb, force=due, t_now=t)
            self._T_prev = Tb
            if self._burning:
                # the hot spots' reacted mass enters the gas (mixture mass and energy
                # unchanged); the parcels that ignited in this step start their surface
                # burn in the next
                bed.burn(dt, hs.reacted_mean(), None)
                bed.ignited = np.isfinite(hs.t_ignition)
                E = bed.internal_energy() + float(0.5 * bed.mnode @ (bed.u ** 2))
        if self.fronts is not None:
            self.record_fronts()
        wr = stepper.work_right
        scale = abs(self.work) + abs(wr) + abs(self.E0)
        if scale > 0.0:
            self.err = max(self.err, abs(E - self.E0 - self.work - wr) / scale)

    def _right_value(self, t: float, dt: float) -> float:
        """The right end's value for the step from t (:meth:`.Boundary.value`), checked."""
        bed, r = self.bed, self.right
        if r.constant is not None:
            return r.constant
        try:
            v = float(r.value(t, dt, float(bed.x[-1]), float(bed.u[-1])))
        except NumericalError:
            raise
        except Exception as exc:     # a user's boundary: say where it failed
            raise InputError(f"the right boundary {r!r} failed at t = {t:.6g} s "
                             f"({type(exc).__name__}: {exc})") from exc
        return check_end_value(r, v, t)

    def _projected(self, elapsed: float, t: float, t_first: float) -> float:
        """The run's remaining wall time [s] at the pace of a window (``elapsed`` [s]
        from t_first to t [s]); 0 when the window made no progress."""
        if not t > t_first:
            return 0.0
        return elapsed * (self.t_end - t) / (t - t_first)

    def _warn_long(self, total: float, t: float, dt: float) -> bool:
        """Warn (once) that the run projects ``total`` [s] more of wall time; a bound
        would be loose: the step follows the hottest, most compressed cell."""
        t_end = self.t_end
        import warnings

        warnings.warn(RuntimeWarning(
            f"this piston run will take about {total / 60:.3g} min "
            f"at its present pace ({self.steps} steps to t = {t:.3g} s of {t_end:.3g} "
            f"s, step {dt:.3g} s, {self.bed.phi.size} cells)"
            + (", less if a parcel ignites first (stop_at_ignition)"
               if self.stop_at_ignition else "")
            + "; interrupt it (Ctrl-C) and shorten t_end or use fewer cells if "
            "that is not what you meant"),
            stacklevel=4)
        return True


class _Pace:
    """The run's pace, watched every 64 steps: a warning when two windows in a row (of
    at least 5 s each) project a run longer than 2 min, so that a one-off stall (the
    grain or reacting kernel compiling at its first call, ~20 s) does not project 27
    min for a run of 45 s.  The pace is measured from the end of the first step, which
    may include compiling the kernel (~20 s when its cache was dropped)."""

    def __init__(self, ctl: Controller) -> None:
        self.ctl = ctl
        self.t_loop, self.t_first = time.perf_counter(), 0.0
        self.warned = self.slow_before = False

    def watch(self, t: float, dt: float) -> None:
        ctl = self.ctl
        if ctl.steps == 1:
            self.t_loop, self.t_first = time.perf_counter(), t
        if self.warned or ctl.steps % 64:
            return
        now = time.perf_counter()
        if now - self.t_loop > 5.0:
            total = ctl._projected(now - self.t_loop, t, self.t_first)
            if total > 120.0 and self.slow_before:
                self.warned = ctl._warn_long(total, t, dt)
            self.slow_before = total > 120.0
            self.t_loop, self.t_first = now, t
