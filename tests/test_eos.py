"""Hayes EOS: inversion, thermodynamic consistency, sound speed (Appendix 1)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from femhotspot import HMX, eos

S = HMX.solid
rho = st.floats(1500.0, 3500.0)
temp = st.floats(150.0, 6000.0)


def test_ambient_sound_speed_matches_thesis():
    # Thesis Section 4.4.2 / Appendix 1: Csonic = 2767 m/s (MODEL.md: 2766.8).
    assert abs(eos.ambient_sound_speed(S) - 2766.8) < 0.1


def test_ambient_state_is_zero_pressure_zero_energy():
    assert eos.pressure(S.rhos0, S.Ts0, S) == 0.0
    assert eos.energy(S.rhos0, S.Ts0, S) == 0.0
    assert np.isclose(eos.sound_speed(S.rhos0, S.Ts0, S), eos.ambient_sound_speed(S), rtol=1e-14)


@given(rho, temp)
def test_temperature_inverts_energy(r, T):
    es = eos.energy(r, T, S)
    assert np.isclose(eos.temperature(r, es, S), T, rtol=1e-12, atol=1e-9)


@given(rho, temp)
@settings(max_examples=60)
def test_sound_speed_is_isentropic_derivative(r, T):
    # c^2 = (dPs/drhos)_s by central differences along the isentrope through (r, T).
    s = eos.entropy(r, T, S)
    d = r * 1e-5
    p_hi = eos.pressure(r + d, eos.isentrope_temperature(r + d, S, s), S)
    p_lo = eos.pressure(r - d, eos.isentrope_temperature(r - d, S, s), S)
    c2_fd = (p_hi - p_lo) / (2 * d)
    # Central difference error ~ (d^2/6) P''' ; 1e-6 relative is far above it.
    assert np.isclose(eos.sound_speed(r, T, S) ** 2, c2_fd, rtol=1e-6)


@given(rho, temp)
@settings(max_examples=60)
def test_energy_pressure_pair_is_thermodynamically_consistent(r, T):
    # (de/dv)_T = T (dP/dT)_v - P, with v = 1/rho.
    v = 1.0 / r
    dv = v * 1e-6
    de_dv = (eos.energy(1 / (v + dv), T, S) - eos.energy(1 / (v - dv), T, S)) / (2 * dv)
    dT = 1e-3
    dP_dT = (eos.pressure(r, T + dT, S) - eos.pressure(r, T - dT, S)) / (2 * dT)
    rhs = T * dP_dT - eos.pressure(r, T, S)
    scale = abs(rhs) + S.Cv * S.gov * T
    assert abs(de_dv - rhs) < 1e-6 * scale


def test_vectorised_over_arrays():
    r = np.linspace(1800, 2600, 7)[:, None]
    T = np.linspace(300, 3000, 5)[None, :]
    assert eos.pressure(r, T, S).shape == (7, 5)
    assert eos.sound_speed(r, T, S).shape == (7, 5)
    assert eos.temperature(r, eos.energy(r, T, S), S).shape == (7, 5)


def test_grueneisen_is_gov_over_rho():
    assert np.isclose(eos.grueneisen(S.rhos0, S), 2100 / 1900)
