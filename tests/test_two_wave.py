"""Two-wave end states (issue 11): a viscoelastic precursor and a slower plastic wave."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import compaction as cmp

S, C = fh.HMX.solid, fh.HMX.compaction
RHO0 = 0.81 * S.rhos0


def fluxes(rho, u, P, e, D):
    """Mass, momentum and energy fluxes through a wave of speed D (its own frame)."""
    v = u - D
    return np.array([rho * v, P + rho * v * v, rho * v * (e + P / rho + 0.5 * v * v)])


@pytest.mark.parametrize("up", [20.0, 60.0, 90.0])
def test_both_waves_satisfy_their_jump_conditions(up):
    es = fh.end_state(up=up)
    assert es.regime == "two-wave" and math.isclose(es.up, up, rel_tol=1e-9)
    pre, pla = es.precursor, es.plastic
    assert pla.D < pre.D                                   # the plastic wave is slower
    assert math.isclose(pre.D, fh.minimum_wave_speed(0.81), rel_tol=1e-12)
    # the precursor: ambient -> yield state
    ahead = fluxes(RHO0, 0.0, 0.0, 0.0, pre.D)
    mid = fluxes(pre.phi * pre.rhos, pre.u, pre.P, pre.e, pre.D)
    assert np.allclose(mid, ahead, rtol=1e-9, atol=1e-9 * abs(ahead[1]))
    assert pre.phit == 0.81 and math.isclose(pre.phi, cmp.yield_fraction(0.81, C))
    # the plastic wave: yield state -> final state, closed by Ps = beta, phit = f(phi)
    a = fluxes(pre.phi * pre.rhos, pre.u, pre.P, pre.e, pla.D)
    b = fluxes(pla.phi * pla.rhos, pla.u, pla.P, pla.e, pla.D)
    assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * abs(a[1]))
    beta = float(cmp.beta(pla.rhos, pla.phi, pla.phi - pla.phit, C, S.rhos0))
    assert math.isclose(pla.Ps, beta, rel_tol=1e-9)
    assert math.isclose(pla.phit, float(cmp.f(pla.phi, C)), rel_tol=1e-14)
    # and the EOS: energy and temperature of the final state agree
    B = float(cmp.B(pla.phi - pla.phit, C, S.rhos0))
    assert math.isclose(float(S.energy(pla.rhos, pla.T_bulk)) + B, pla.e, rel_tol=1e-10)


def test_two_waves_merge_into_the_single_wave_at_the_limit():
    upmin = fh.single_wave_limit(0.81)
    near = fh.end_state(up=upmin * (1 - 1e-7))
    single = fh.end_state(up=upmin * (1 + 1e-7))
    assert near.regime == "two-wave" and single.regime == "single"
    assert abs(near.plastic.D - single.D) < 1e-3
    assert abs(near.phi - single.phi) < 1e-6
    # and at the yield speed the plastic wave vanishes
    uy = fh.yield_state(0.81).u
    low = fh.end_state(up=uy * (1 + 1e-6))
    assert abs(low.phi - low.precursor.phi) < 1e-4


def test_regimes_follow_the_piston_speed():
    uy = fh.yield_state(0.81).u
    assert 14.3 < uy < 14.5                               # TRANSIENT.md: ~14.4 m/s
    assert fh.end_state(up=10.0).regime == "elastic"
    assert fh.end_state(up=50.0).regime == "two-wave"
    assert fh.end_state(up=200.0).regime == "single"
    speeds = [fh.end_state(up=u).D for u in (20.0, 40.0, 60.0, 80.0, 100.0)]
    assert all(a < b for a, b in zip(speeds, speeds[1:]))   # faster piston, faster wave


def test_steady_solver_still_refuses_two_waves_and_says_why():
    with pytest.raises(fh.InputError, match="two-wave"):
        fh.solve_wave(up=60.0)
    with pytest.raises(fh.InputError, match="outside the two-wave regime"):
        fh.two_wave_state(up=200.0)
