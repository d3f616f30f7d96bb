"""The piston's summary numbers do not depend on the bed length or a numerical knob
(issue 31 item 1): start_length from the reference point, no developed number where no
parcel qualifies, the ignited mass over the mass the wave has passed, the ignition delay
only once the parcels agree."""

import warnings

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import GrainSizes
from femhotspot.transient import PistonResult, solve_piston
from femhotspot.transient import lagrangian as lag

BED = fh.HMX.replace(grain__R0=GrainSizes.table([20e-6, 10e-6], [0.5, 0.5]))


def _quiet(**kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # the first step's pace
        return solve_piston(500.0, kinetics="henson", grain="fem", **kw)


def test_summary_does_not_move_when_the_bed_is_longer():
    """The same run (cells of one size, one window) in a 2 mm and a 4 mm bed: every
    number of the summary agrees (to round-off; the far cells only sit at rest), the
    ignited mass fraction too, which divided by the whole bed (0.68 -> 0.34) before."""
    a, b = (_quiet(t_end=0.6e-6, length=L, ncells=n, nr=8, snapshots=30, material=BED)
            .summary() for L, n in ((2e-3, 500), (4e-3, 1000)))
    assert not a["reached_right"] and not b["reached_right"]
    assert a["ignited"] and 0.3 < a["ignited_mass_fraction"] < 1.0
    for k, v in a.items():
        if k in ("ncells", "seconds"):
            continue
        if k in ("energy_error", "mass_error"):
            # the scheme's round-off diagnostics, relative to the bed's whole energy:
            # 2.37e-15 against 2.38e-15 with numpy 1.24; what they say is that they are
            # round-off, in either bed
            assert v < 1e-12 and b[k] < 1e-12, k
            continue
        if isinstance(v, float):
            assert b[k] == pytest.approx(v, rel=1e-9, abs=1e-300), k
        else:
            assert b[k] == v, k


def test_a_bed_shorter_than_start_length_reports_no_developed_number():
    """0.8 mm at 500 m/s, shorter than start_length (0.917 mm): every parcel carries the
    start-up.  Before, all of them counted as settled (T_peak 2470.8 K against the
    steady 2359 K in such a bed, t_ignition from the start-up, T_peak_startup None)."""
    r = _quiet(t_end=0.45e-6, length=0.8e-3, nr=8, snapshots=20)
    s = r.summary()
    assert s["start_length"] > 0.8e-3
    assert s["T_peak"] is None and "no longer than start_length" in s["T_peak_note"]
    assert s["T_peak_startup"] == s["T_peak_all"]
    assert s["T_peak_unsettled_max"] is None
    assert s["ignited"] is None and "no longer than start_length" in s["ignition_note"]
    assert s["t_ignition"] is None and s["x_ignition"] is None
    assert s["ignition_delay"] is None
    assert s["t_ignition_all"] is not None and s["t_ignition_all"] < 0.1e-6   # the face


def test_start_length_is_measured_from_the_reference_point():
    """Not from the head, which the integration's perturbation places (1.082 mm at
    500 m/s with 1e-4): the steady zone length from the 1 % point (0.917 mm)."""
    es = fh.end_state(up=500.0)
    mut = lag.relaxation_time(1e4, es.D, fh.HMX)
    L0 = lag._start_length(es, 0.81, mut, fh.HMX)
    zone = fh.solve_wave(up=500.0, mut=mut).summary()
    assert L0 == pytest.approx(zone["zone_length"], rel=1e-6)
    assert L0 < zone["zone_length_from_head"] - 0.1e-3


def test_stop_at_ignition_without_a_start_length(monkeypatch):
    """start_length None (the steady wave could not be solved): every parcel is watched
    and counts (it compared x0 >= None before)."""
    monkeypatch.setattr(lag, "_start_length", lambda *a: None)
    r = _quiet(t_end=0.15e-6, length=0.6e-3, nr=8, snapshots=20, stop_at_ignition=True)
    s = r.summary()
    assert r.info["stopped_at_ignition"] and s["ignited"]
    assert s["t_ignition"] == s["t_ignition_all"]


def _synthetic(delay, n, L0=0.9e-3):
    """A PistonResult of n parcels 20 um apart: parcel i is reached at (i + 5) ns and
    ignites delay(x0) [s] later."""
    t = np.linspace(0.0, 4e-7, 8001)
    x0 = (np.arange(n) + 0.5) * 2e-5
    m = x0 * 0.81 * fh.HMX.solid.rhos0
    arrive = (np.arange(n) + 5.0) * 1e-9
    phi = np.where(t[:, None] >= arrive[None, :], 0.99, 0.81)
    z = np.zeros((t.size, n))
    return PistonResult(t=t, m=m, x=z, u=z, phi=phi, phit=phi, rhos=z, Ps=z, P=z,
                        T_bulk=z, energy_error=0.0, mass_error=0.0, steps=1, seconds=0.0,
                        mut=1e-11, reached_right=False, phi0=0.81,
                        T_peak_history=z + 300.0, reacted_max=z,
                        t_ignition=arrive + delay(x0), info={"start_length": L0})


def test_ignition_delay_only_once_the_outermost_parcels_agree():
    """The measured form (500 m/s): the delay rises to its developed value over about a
    third of start_length beyond it.  A bed that ends 0.6 mm past start_length still
    shows the rise (no delay, a note); one that ends 1.5 mm past it gives the developed
    value within DELAY_RTOL."""
    def rising(x0):
        return 95e-9 - 40e-9 * np.exp(-(x0 - 0.9e-3) / 0.3e-3)

    s = _synthetic(rising, 75)._ignition()
    assert s["ignition_delay"] is None and "still changes" in s["ignition_delay_note"]
    s = _synthetic(rising, 120)._ignition()
    assert s["ignition_delay"] == pytest.approx(95e-9, rel=PistonResult.DELAY_RTOL)
    assert "ignition_delay_note" not in s and s["ignition_delay_parcels"] >= 3
    s = _synthetic(rising, 47)._ignition()                # 0.04 mm past it: 2 parcels
    assert s["ignition_delay"] is None and "too few" in s["ignition_delay_note"]
