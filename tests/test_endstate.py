"""End states, inverse solve, single-wave limit, shock jump, Hugoniot (Sections 4.2, 4.3.1)."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import HMX, eos
from femhotspot import compaction as cmp

S, C = HMX.solid, HMX.compaction


def test_thesis_pairs_D_to_up():
    # Thesis Section 4.4: D = 748.2 m/s <-> up = 106 m/s, D = 3500 m/s <-> up = 1053 m/s;
    # MODEL.md gives the digits 106.08 and 1052.7 that the algebra reproduces.
    assert abs(fh.end_state(D=748.2).up - 106.08) < 0.02
    assert abs(fh.end_state(D=3500.0).up - 1052.7) < 0.1


@pytest.mark.parametrize("up", [106.08, 150.0, 500.0, 1052.7])
def test_up_D_up_round_trip(up):
    es = fh.end_state(up=up)
    assert abs(es.up - up) < 1e-8 * up
    assert abs(fh.end_state(D=es.D).up - up) < 1e-8 * up


def test_minimum_wave_speed():
    dmin = fh.minimum_wave_speed(0.81)
    assert abs(dmin - 748.17) < 0.01
    assert fh.end_state(D=dmin * (1 + 1e-7)).regime == "single"


def test_three_roots_just_below_limit_one_above():
    below = fh.end_state(D=748.17)
    assert below.regime == "two-wave"
    assert len(below.roots) == 3
    el, pl, final = below.roots
    assert el.branch == "elastic" and pl.branch == "plastic"
    phiy = cmp.yield_fraction(0.81, C)
    # The close pair straddles the yield point.
    assert el.phi < phiy < pl.phi
    assert pl.phi - el.phi < 1e-5
    above = fh.end_state(D=748.18)
    assert above.regime == "single" and len(above.roots) == 1
    assert np.isclose(above.phi, final.phi, atol=1e-5)


def test_close_elastic_pair_is_found_further_below():
    es = fh.end_state(D=747.0)
    assert len(es.roots) == 3
    gap = es.roots[1].phi - es.roots[0].phi
    assert 5e-5 < gap < 2e-4  # MODEL.md: ~1e-4 apart


@pytest.mark.parametrize("D", [748.2, 1500.0, 2500.0, 3500.0, 6000.0])
def test_end_state_satisfies_dimensional_jump_conditions(D):
    es = fh.end_state(D=D)
    rho00 = 0.81 * S.rhos0
    rho = es.phi * es.rhos
    # mass, momentum, energy between ambient and end state (lab frame, piston speed up)
    assert math.isclose(rho00 * D, rho * (D - es.up), rel_tol=1e-12)
    assert math.isclose(es.P, rho00 * D * es.up, rel_tol=1e-10)
    e = eos.energy(es.rhos, es.T_bulk, S) + cmp.B(es.phi - es.phit, C, S.rhos0)
    assert math.isclose(e, 0.5 * es.up ** 2, rel_tol=1e-9)
    # equilibrium: Ps = beta and phit = f(phi)
    beta = cmp.beta(es.rhos, es.phi, es.phi - es.phit, C, S.rhos0)
    assert math.isclose(es.Ps, beta, rel_tol=1e-9)
    assert math.isclose(es.phit, cmp.f(es.phi, C), rel_tol=1e-12)
    assert math.isclose(eos.pressure(es.rhos, es.T_bulk, S), es.Ps, rel_tol=1e-9)


@pytest.mark.parametrize("D", [2800.0, 3500.0, 5000.0, 8000.0])
def test_shock_jump_residuals(D):
    sh = fh.shock_jump(D=D, phi0=0.81)
    r0, r1 = S.rhos0, sh.rhos
    v0, v1 = -D, sh.v
    mass = (r0 * v0 - r1 * v1) / (r0 * D)
    mom = (r0 * v0 ** 2 - (r1 * v1 ** 2 + sh.Ps)) / (r0 * D ** 2)
    en = (r0 * v0 * (0.5 * v0 ** 2) - (r1 * v1 * (sh.es + 0.5 * v1 ** 2) + sh.Ps * v1)) / (
        r0 * D ** 3)
    assert max(abs(mass), abs(mom), abs(en)) < 1e-10
    assert math.isclose(eos.pressure(sh.rhos, sh.T, S), sh.Ps, rel_tol=1e-10)
    assert sh.rhos > S.rhos0 and sh.T > S.Ts0 and sh.u > 0


def test_shock_tends_to_ambient_at_sound_speed():
    cs = eos.ambient_sound_speed(S)
    jumps = [fh.shock_jump(D=cs * (1 + eps)) for eps in (1e-1, 1e-2, 1e-3, 1e-4)]
    drho = [j.rhos - S.rhos0 for j in jumps]
    dT = [j.T - S.Ts0 for j in jumps]
    assert all(a > b > 0 for a, b in zip(drho, drho[1:]))
    assert all(a > b > 0 for a, b in zip(dT, dT[1:]))
    # A weak shock's jump is linear in the overdrive (D - Csonic)/Csonic: each tenfold
    # smaller overdrive gives a tenfold smaller jump, so the state tends to ambient.
    ratios = np.array(drho[1:]) / np.array(drho[:-1])
    assert np.all(np.abs(ratios[1:] - 0.1) < 0.01)
    assert drho[-1] / S.rhos0 < 1e-4 and dT[-1] < 0.02
    sub = fh.shock_jump(D=0.99 * cs)
    assert sub.rhos == S.rhos0 and sub.Ps == 0.0


def test_hugoniot_loci_monotone():
    h = fh.hugoniot(0.81, n=12, D_max=4000)
    assert np.all(np.diff(h.up) > 0)
    assert np.all(np.diff(h.P) > 0)
    assert np.all(np.diff(h.V) < 0)
    assert np.all(h.V > h.solid_V.min() * 0.9)
    assert np.isclose(h.D[0], h.D_min, rtol=1e-6)


@pytest.mark.parametrize("phi0", [0.655, 0.5, 1.0, 1.2, float("nan"), 0.99])
def test_bad_phi0(phi0):
    with pytest.raises(ValueError, match="phi0"):
        fh.end_state(D=800.0, phi0=phi0)


@pytest.mark.parametrize("kw", [{"D": 0.0}, {"D": -5.0}, {"D": float("inf")},
                                {"up": float("nan")}, {"up": -1.0}, {}, {"D": 800, "up": 100}])
def test_bad_speeds(kw):
    with pytest.raises(ValueError):
        fh.end_state(**kw)


def test_up_below_single_wave_limit_names_the_limit():
    # the single-wave inverse refuses and names the limit; end_state gives both waves
    with pytest.raises(ValueError, match=r"106\.07\d m/s") as ei:
        fh.wave_speed(up=80.0)
    assert "two-wave" in str(ei.value)
    assert fh.end_state(up=80.0).regime == "two-wave"


# ------------------------------------------------------- near the regime limits (TW, EL)
def test_the_yield_speed_itself_is_the_elastic_wave_to_the_yield_state():
    """TW12/EL02: up = u_y exactly was refused as 'outside the two-wave regime (14.404,
    106.072)', which reads as inside."""
    y = fh.yield_state(0.81)
    es = fh.end_state(up=y.u)
    assert es.regime == "elastic" and es.up == y.u
    assert abs(es.phi - y.phi) < 1e-9 and abs(es.D / fh.minimum_wave_speed(0.81) - 1) < 1e-9


def test_just_above_the_yield_speed_is_refused_in_words_or_solved():
    """TW13/EL01/EL06/EL08: 1e-9 above u_y raised SciPy's bracket error; within 1e-6 it
    is now an InputError that says why, and from 2e-6 on the two-wave state solves."""
    from femhotspot.steady.endstate import YIELD_GAP

    u_y = fh.yield_state(0.81).u
    with pytest.raises(fh.InputError, match=r"within 1e-06 of the yield state's particle"):
        fh.end_state(up=u_y * (1 + 1e-9))
    with pytest.raises(fh.InputError, match="within 1e-06"):
        fh.solve_wave(up=u_y * (1 + 1e-9), mut=1e-9)
    es = fh.end_state(up=u_y * (1 + 2 * YIELD_GAP))
    assert es.regime == "two-wave" and es.plastic.phi > es.precursor.phi


def test_just_below_the_single_wave_limit_is_two_waves():
    """TW16/EL04: u_min (1 - 1e-12) was 'outside the two-wave regime (14.404,
    106.072)'; it is the merged structure, continuous with the single wave."""
    um = fh.single_wave_limit(0.81)
    a, b = fh.end_state(up=um * (1 - 1e-12)), fh.end_state(up=um)
    assert a.regime == "two-wave" and b.regime == "single"
    assert abs(a.D / b.D - 1) < 1e-6 and abs(a.phi / b.phi - 1) < 1e-6


def test_an_extreme_relaxation_time_is_named():
    """TW21: mut = 1e-30 s gave 'no unstable direction' with no word of mut."""
    with pytest.raises(fh.IntegrationError, match=r"Omega = 1\.99e\+23.*check mut"):
        fh.solve_wave(up=50.0, mut=1e-30)


def test_threshold_refuses_a_lower_end_within_the_yield_gap():
    """EL07: exit 3 after the first probe failed."""
    from femhotspot.config import load_config
    from femhotspot.studies.threshold import ignition_threshold

    base = load_config(None, ["kinetics.preset=henson", "hotspot.nr=20"])
    u_y = fh.yield_state(0.81).u
    with pytest.raises(fh.InputError, match="not above the yield state's particle speed"):
        ignition_threshold(base, up_lo=u_y * (1 + 1e-9), up_hi=300.0, grid_check=False)


def test_a_steady_plastic_wave_too_weak_to_integrate_says_why():
    """EL03: 1e-6 above u_y the end state solves but the structure does not: the
    message now says the plastic wave vanishes there."""
    u_y = fh.yield_state(0.81).u
    with pytest.raises(fh.IntegrationError, match="nearly no wave"):
        fh.solve_wave(up=u_y * (1 + 1e-6), omega_speed=fh.minimum_wave_speed(0.81))


SCAN_MATERIALS = {"hmx": fh.HMX,
                  "soft": fh.HMX.replace(compaction__sigma0=2e5, compaction__kap=0.05),
                  "stiff": fh.HMX.replace(compaction__sigma0=5e6, compaction__muc=30.0)}


@pytest.mark.skipif(not __import__("femhotspot._jit", fromlist=["x"]).HAVE_NUMBA,
                    reason="the compiled scan needs numba")
@pytest.mark.parametrize("name", sorted(SCAN_MATERIALS))
def test_the_compiled_scan_finds_the_array_formulas_roots(name, monkeypatch):
    """issue 32 item 4: the end-state scan runs compiled (the scalar g_point, a top-down
    search for the final root) and must find the roots of the array formulas: every
    root of every (phi0, D) to 1e-12 in phi (the states to 1e-9: a root a hair above
    phi0 has up ~ phi - phi0, which round-off in phi moves relatively more), and the
    same end states for piston speeds either side of the single-wave limit."""
    from femhotspot.steady import endstate

    m = SCAN_MATERIALS[name]

    def attempt(fn):
        try:
            return fn()
        except (fh.InputError, fh.NumericalError) as exc:   # beyond the model: alike
            return str(exc)[:40]

    def states():
        out = {}
        for phi0 in (0.73, 0.81, 0.9):
            for D in (748.0, 900.0, 1500.0, 5000.0):
                out[phi0, D] = [(r.phi, r.up, r.Ps, r.T_bulk)
                                for r in endstate.end_state_roots(D=D, phi0=phi0,
                                                                  material=m)]
                out[phi0, "final", D] = attempt(lambda D=D, phi0=phi0: endstate.piston_speed(
                    D=D, phi0=phi0, material=m))
            for up in (60.0, 200.0, 1200.0):
                out[phi0, "up", up] = attempt(lambda up=up, phi0=phi0: [
                    (es.D, es.phi, es.Ps, es.T_bulk) for es in
                    [endstate.end_state(up=up, phi0=phi0, material=m)]])
        return out

    fast = states()
    monkeypatch.setattr(endstate, "SCAN_BACKEND", "numpy")
    endstate._minimum_wave_speed.cache_clear()
    ref = states()
    endstate._minimum_wave_speed.cache_clear()
    assert fast.keys() == ref.keys()
    for key, want in ref.items():
        got = fast[key]
        if isinstance(want, str):
            assert got == want, key
            continue
        if isinstance(want, float):
            assert got == pytest.approx(want, rel=1e-9), key
            continue
        assert len(got) == len(want), key
        for a, b in zip(got, want):
            assert a[0] == pytest.approx(b[0], rel=1e-12), key
            assert a == pytest.approx(b, rel=1e-9, abs=1e-6), key
