"""The run to detonation of a burning piston run: its fronts, run distance and speed.

A run with a gas phase and a burn (:mod:`.gas`) is read off its snapshots:

* the **lead front**: the cell farthest from the piston that moves at 1 % or more of the
  piston's largest speed (the compaction wave's foot, or the detonation's shock);
* the **burn front**: the cell farthest from the piston whose burnt fraction is 1 % or
  more (above the hot spots' seeds, ~1e-4, and marking the surface burn);
* the **detonation speed**: the least-squares slope of the lead front over the last
  half of the window of measurement (the snapshots in which both fronts exist, until
  the lead front first reaches the bed's last 5 %, where the far end acts on it and
  after which its reflections are not measured), as
  ``wave_speed`` is measured; it is a detonation's when the burn front runs with the
  lead front there (their fitted speeds within :data:`TOGETHER`): the burn has caught
  the compaction wave and runs with its shock (the combustion front overtakes the
  compaction wave, the definition of the two-phase DDT literature, e.g. Baer and
  Nunziato 1986);
* the **detonation**: the lead front's speed, each speed measured over a stride of
  snapshots in which the front crosses :data:`SPAN` cells or more (so that the cells'
  discreteness does not pass for a change of speed), stays within :data:`STEADY` of
  the detonation speed for three snapshots or more before the window ends
  (``detonated``);
* the **run distance** and the **time to detonation**: where the lead front first runs
  at :data:`RUN_FRACTION` (90 %) of the detonation speed, its speed the least-squares
  slope over the time in which it crosses :data:`SPAN` cells at that speed, read off
  the fronts of every step (``PistonResult.fronts_history``, which a run with a gas
  phase records; a result without it, e.g. a file written before, is read off its
  snapshots, over the strides above) and interpolated in time (so that it moves with
  the grid and with the parameters without the snapshots' steps; what is left is a
  wiggle of ~0.4 % about its trend with the phase of the front's cell crossings, which
  a calibration's secants span: :mod:`femhotspot.studies.calibrate`), the distance the
  burn front's position then, from the bed's initial face (x = 0).  A convention,
  stated: the waves of this model accelerate smoothly into their detonation over
  millimetres, and where one reads "detonation" on that approach sets the number (in
  the run-up case of docs/gas_phase.md 2.4 mm at 90 %, 3.9-4.1 mm where it stays
  within 3 %).  The 90 % point lies where the speed still rises steeply, so that it
  converges under
  refinement (docs/gas_phase.md, section 1.5); the point where the speed comes within
  3 % for good lies on the slow tail of the approach, where a speed error of 1 %
  moves it by a tenth of a microsecond, and it did not converge.

None of this uses a reference speed, so that the detonation speed can be checked
against the Chapman-Jouguet speed independently.  The detonation speed and the
settled test are read off the snapshots (a few dozen over the run suffice: the speed
is a fit over half the window); the run's end does not depend on them.  Read off the
snapshots instead, as the first version did, the prompt case's run distance moved by
4 % between 41 and 111 snapshots, and the run-up case's read 1-7 % longer from
snapshots 25 ns apart than from 6 ns apart.

The numbers are None, with a note, when the window ends before the speed has settled
(or before three snapshots after it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["fronts", "state_fronts", "run_to_detonation", "STEADY", "TOGETHER", "SPAN", "MOVING",
           "BURNING", "RUN_FRACTION"]

#: A detonation: every interval's speed of the lead front within this of its speed [-].
STEADY = 0.03
#: Burn front and lead front together: fitted speeds within this of each other [-].
TOGETHER = 0.05
#: The lead front's speed is measured over strides in which it crosses this many cells.
SPAN = 10
#: The lead front: speed >= MOVING x the piston's largest speed [-].
MOVING = 0.01
#: The burn front: burnt fraction >= BURNING [-].
BURNING = 0.01
#: The run ends where the lead front first runs at this fraction of the detonation
#: speed [-].
RUN_FRACTION = 0.9


def _last(x, field, level):
    """(index, position) in each row of ``field`` (shape (nt, n), at positions ``x``) of
    the last cell at or above ``level``: -1 and NaN where there is none, the position
    interpolated to where the field crosses the level."""
    mask = field >= level
    n = field.shape[1]
    idx = np.where(mask.any(axis=1), n - 1 - np.argmax(mask[:, ::-1], axis=1), -1)
    pos = np.full(idx.size, np.nan)
    for k, i in enumerate(idx):
        if i < 0:
            continue
        pos[k] = x[k, i]
        if i + 1 < n and field[k, i] > field[k, i + 1]:
            f = (field[k, i] - level) / (field[k, i] - field[k, i + 1])
            pos[k] += f * (x[k, i + 1] - x[k, i])
    return idx, pos


def fronts(result) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The lead front and the burn front in every snapshot: the cell index of each (-1
    where there is none) and its position [m] (NaN where none), linearly interpolated
    to where the cells' speed (the burnt fraction) crosses its level, so that a front
    moves smoothly rather than a cell at a time; four arrays of shape (nt,)."""
    up = float(result.info.get("up_max") or np.max(np.abs(result.u)))
    li, lx = _last(result.x, np.abs(result.u), MOVING * up)
    bi, bx = _last(result.x, result.burnt, BURNING)
    return li, lx, bi, bx


def state_fronts(x, u, burnt, up: float) -> tuple[float, float, float, float]:
    """The lead front and the burn front of one state (as :func:`fronts`): the cells'
    centres ``x`` [m], velocities ``u`` [m/s] and burnt fractions, and the piston's
    largest speed ``up`` [m/s]; (lead cell, lead position [m], burn cell, burn
    position [m]), -1 and NaN where a front is not there.  The piston solver records
    them after every step of a run with a gas phase (``PistonResult.fronts_history``)."""
    li, lx = _last(x[None], np.abs(u)[None], MOVING * up)
    bi, bx = _last(x[None], burnt[None], BURNING)
    return float(li[0]), float(lx[0]), float(bi[0]), float(bx[0])


def _window_slopes(t, x, centres, half):
    """The least-squares slope of x(t) over the samples within ``half`` of each centre
    (NaN where fewer than three), by running sums."""
    def run(a):
        return np.concatenate(([0.0], np.cumsum(a)))

    c1, cx, ctt, ctx = run(t), run(x), run(t * t), run(t * x)
    lo = np.searchsorted(t, centres - half)
    hi = np.searchsorted(t, centres + half, side="right")
    n = hi - lo
    St, Sx, Stt, Stx = (c[hi] - c[lo] for c in (c1, cx, ctt, ctx))
    den = n * Stt - St * St
    ok = (n >= 3) & (den > 0.0)
    return np.where(ok, (n * Stx - St * Sx) / np.where(ok, den, 1.0), np.nan)


def _run_end(history, t0: float, t1: float, D: float, dx: float) -> float | None:
    """The first time in [t0, t1] at which the lead front of the per-step ``history``
    (``PistonResult.fronts_history``) runs at RUN_FRACTION of D [m/s], on a grid of
    tau / 20 and interpolated between its points; None when it does not.  The speed is
    the least-squares slope of the front's positions over the time tau = SPAN dx / D in
    which it crosses SPAN cells: the per-step position jitters by a fraction of a cell
    as the front crosses cells, which the difference of the window's two ends carries
    whole (2-3 % of the speed in the run-up case: 2.43 and 2.32 mm on 2000 and 4000
    cells) and the slope averages over the window's crossings (2.410 and 2.407 mm)."""
    th, lead, lx = history[0], history[1], history[2]
    on = (th >= t0) & (th <= t1) & (lead >= 0) & np.isfinite(lx)
    tau = SPAN * dx / D
    if np.count_nonzero(on) < 3 or t1 - t0 <= tau:
        return None
    tg = np.arange(t0 + 0.5 * tau, t1 - 0.5 * tau, tau / 20.0)
    speeds = _window_slopes(th[on], lx[on], tg, 0.5 * tau)
    above = np.flatnonzero(speeds >= RUN_FRACTION * D)
    if above.size == 0:
        return None
    j = int(above[0])
    if j == 0 or not np.isfinite(speeds[j - 1]):
        return float(tg[j])
    s0, s1 = speeds[j - 1], speeds[j]
    return float(tg[j - 1] + (RUN_FRACTION * D - s0) / (s1 - s0) * (tg[j] - tg[j - 1]))


def run_to_detonation(result) -> dict[str, Any]:
    """The detonation keys of :meth:`PistonResult.summary` (module docstring):
    ``detonated``, ``time_to_detonation`` [s], ``run_distance`` [m],
    ``detonation_speed`` [m/s], ``peak_pressure`` [Pa] (the largest mixture pressure of
    the snapshots before the lead front reaches the bed's last 5 %: the run's, not a
    reflection off the far end, which can be several times the CJ pressure) and
    ``detonation_note`` (why a number is None, else "")."""
    lead, xl_all, burn, xb_all = fronts(result)
    t = result.t
    n = result.u.shape[1]
    # the window of measurement: both fronts there, the lead front short of the bed's
    # last 5 % (as reached_right's), where the far end starts to act on it
    # (what comes after, the far end's reflections, is not measured)
    far = np.flatnonzero(lead >= int(0.95 * n))
    stop = int(far[0]) if far.size else t.size
    out = {"detonated": False, "time_to_detonation": None, "run_distance": None,
           "detonation_speed": None, "peak_pressure": float(np.max(result.P[:max(stop, 1)])),
           "detonation_note": ""}
    win = np.flatnonzero((burn[:stop] >= 0) & (lead[:stop] >= 0))
    breaks = np.flatnonzero(np.diff(win) > 1)
    if breaks.size:
        win = win[breaks[-1] + 1:]      # the burn's last unbroken stretch before then
    ever = burn.max() >= 0
    tail = win[win.size // 2:]
    if tail.size < 3:
        out["detonation_note"] = (
            "nothing burns in this window (no parcel has burnt 1 % of its solid)" if not ever
            else "fewer than six snapshots in which both fronts are measured: no "
            "detonation speed; run longer or store more snapshots")
        return out
    D = float(np.polyfit(t[tail], xl_all[tail], 1)[0])
    Db = float(np.polyfit(t[tail], xb_all[tail], 1)[0])
    if not (D > 0.0 and abs(Db / D - 1.0) <= TOGETHER):
        out["detonation_note"] = (
            "the burn has not caught the compaction wave by the end of the window (the "
            f"burn front runs at {Db:.4g} m/s, the lead front at {D:.4g} m/s): no "
            "transition to detonation yet; run longer (t_end, with a longer bed)")
        return out
    # the lead front's speed over strides in which it crosses SPAN cells at least, so
    # that the cells' discreteness (a cell crossed per interval) does not pass for a
    # change of speed however closely the snapshots are spaced
    dx = float(result.info.get("length", result.x[0, -1] - result.x[0, 0])) / n
    stride = max(1, math.ceil(SPAN * dx / (D * float(np.mean(np.diff(t[win]))))))
    if win.size <= stride:
        stride = win.size - 1
    speeds = (xl_all[win[stride:]] - xl_all[win[:-stride]]) / (t[win[stride:]]
                                                                - t[win[:-stride]])
    off = np.abs(speeds / D - 1.0) > STEADY
    k = int(win[0] if not off.any() else win[np.flatnonzero(off)[-1] + 1])
    if np.count_nonzero(win >= k) < 3:
        out["detonation_note"] = (
            f"the wave runs at {D:.4g} m/s with the burn, but its speed has not settled "
            "for three snapshots before the window ends (or the wave reaches the far "
            "end): no transition to detonation yet; run longer, with a longer bed")
        return out
    out.update(detonated=True, detonation_speed=D)
    history = getattr(result, "fronts_history", None)
    ts = None if history is None else _run_end(history, float(t[win[0]]),
                                               float(t[win[-1]]), D, dx)
    if ts is not None:
        # the run's end from the fronts of every step: no snapshot spacing in it
        hb = history[4]
        ok = np.isfinite(hb)
        out.update(time_to_detonation=ts,
                   run_distance=float(np.interp(ts, history[0][ok], hb[ok])))
        return out
    # from the snapshots (a result without the per-step fronts): the first stride at
    # RUN_FRACTION of D, interpolated from the one before (the speeds stand at their
    # strides' mid-times)
    tm = 0.5 * (t[win[stride:]] + t[win[:-stride]])
    above = np.flatnonzero(speeds >= RUN_FRACTION * D)
    j = int(above[0])
    ts = float(tm[0])
    if j > 0:
        s0, s1 = speeds[j - 1], speeds[j]
        ts = float(tm[j - 1] + (RUN_FRACTION * D - s0) / (s1 - s0) * (tm[j] - tm[j - 1]))
    out.update(time_to_detonation=ts,
               run_distance=float(np.interp(ts, t[win], xb_all[win])))
    return out
