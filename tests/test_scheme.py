"""The per-cell formulas written once (femhotspot.transient.scheme, the melting law of
femhotspot.grain.enthalpy): the numpy path calls them on arrays, the compiled kernels
on floats.  Here each is run both ways on the same random cells, and the two must be
equal to the bit (no fast-math in the wrapper), so that a branch written for arrays
only (np.where returning a 0-d array, np.clip of a float) or a float-only construct
fails here and not as a silent difference between the backends."""

import numpy as np
import pytest

from femhotspot._jit import HAVE_NUMBA
from femhotspot.grain import enthalpy
from femhotspot.transient import scheme

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed")

RNG = np.random.default_rng(7)
N = 400


def _cells():
    p = RNG.uniform(0.6, 1.0, N)
    return dict(
        p=p, p_n=p - RNG.uniform(-1e-3, 2e-3, N), phit=p - RNG.uniform(-0.01, 0.04, N),
        dphit=RNG.uniform(0, 1, N), Ps=RNG.normal(0, 1e9, N), dPr=RNG.uniform(1e6, 1e8, N),
        dPe=RNG.uniform(1e3, 3e3, N), rhos=RNG.uniform(1800, 2200, N),
        v=RNG.uniform(4.5e-4, 7e-4, N), h=RNG.uniform(0, 2, N), dh=RNG.uniform(0, 50, N),
        dpe=RNG.uniform(0, 1, N), g=RNG.normal(0, 1e9, N), g_n=RNG.normal(0, 1e9, N),
        dg=RNG.normal(0, 1e12, N), d=RNG.normal(0, 10, N), dl=RNG.normal(0, 10, N),
        dr=RNG.normal(0, 10, N), lim=RNG.uniform(0, 1, N), cs=RNG.uniform(2e3, 4e3, N),
        dx=RNG.uniform(1e-6, 3e-6, N))


def _compiled(f):
    import numba

    return numba.njit(lambda *a: f(*a))


def _both(f, arrays, scalars):
    """f on whole arrays, and compiled on each cell's floats."""
    want = f(*[arrays[k] if isinstance(k, str) else k for k in scalars])
    want = want if isinstance(want, tuple) else (want,)
    cf = _compiled(f)
    for i in range(N):
        got = cf(*[float(arrays[k][i]) if isinstance(k, str) else k for k in scalars])
        got = got if isinstance(got, tuple) else (got,)
        for w, g in zip(want, got, strict=True):
            assert isinstance(g, (float, int)), type(g)      # a float, not a 0-d array
            assert np.asarray(w)[i] == g or (np.isnan(np.asarray(w)[i]) and np.isnan(g))


@pytest.mark.parametrize("trap", [True, False])
def test_yield_end_and_newton_update(trap):
    c = _cells()
    _both(scheme.yield_end, c, (0.655, 0.913, 1e-11, 2e-11, "p", "p_n", "phit", 0.135, trap))
    _both(scheme.newton_update, c, ("p", "p_n", "g", "g_n", "dg", 2e-11, trap, "phit",
                                    0.03 * (1 - 1e-6)))


def test_rate_limiter_viscosity_cfl_dissipation():
    c = _cells()
    _both(scheme.elastic_fraction, c, ("p", "phit", "dphit", 0.03 * (1 - 1e-6)))
    _both(scheme.compaction_rate, c, ("p", "Ps", "dPr", "dPe", "rhos", "v", "h", "dh",
                                      "dpe", 6e6, 1900.0, 100.0))
    c["d"] = np.where(c["d"] == 0.0, 1.0, c["d"])
    _both(scheme.limiter, c, ("dl", "d", "dr"))
    _both(scheme.viscosity, c, (2.0, 0.1, "v", "d", "lim", "cs"))
    _both(scheme.cfl_bound, c, ("dx", "cs", 2.0, "d"))
    _both(scheme.dissipation, c, ("Ps", "g", "h", "dh", "rhos", "dPr", "p", "p_n", "phit",
                                  "dphit"))


def test_melting_law_formulas():
    um, lat = 220.0, 146.7
    theta = np.concatenate([RNG.uniform(-50, 600, N - 4), [um, um + lat, 0.0, 1e-300]])
    c = {"theta": theta, "piece": enthalpy.melt_piece(theta, um, lat)}
    _both(enthalpy.melt_temperature, c, ("theta", 300.0, um, lat))
    _both(enthalpy.melt_excess, c, ("theta", um, lat))
    _both(enthalpy.melt_piece, c, ("theta", um, lat))
    _both(enthalpy.melt_liquid_fraction, c, ("theta", um, lat))
    _both(enthalpy.melt_linearization, c, ("piece", um, lat))
    _both(enthalpy.melt_slope, c, ("theta", um, lat))
    # the pieces at the two switches: the onset is solid, the plateau's end liquid
    assert c["piece"][-4:].tolist() == [0, 2, 0, 0]


def test_grain_step_formulas():
    """The grain step's formulas (femhotspot.grain.stage): the stage residual and its
    round-off scale, the reaction's Newton diagonal, the capped trapezoid, its
    right-hand side and TR-BDF2's extrapolation, numpy's and the kernels' alike."""
    from femhotspot.grain import stage

    c = dict(Mu=RNG.normal(0, 300, N), KT=RNG.normal(0, 1e3, N), src=RNG.normal(0, 50, N),
             b=RNG.normal(0, 300, N), aMu=RNG.uniform(0, 300, N), aKT=RNG.uniform(0, 1e3, N),
             c=RNG.uniform(0, 0.1, N), qW=RNG.uniform(0, 30, N), jac=RNG.normal(0, 1, N),
             slope=RNG.integers(0, 2, N).astype(float), lam=RNG.uniform(0, 1, N),
             cp=RNG.uniform(0, 1e-6, N), rate=RNG.uniform(0, 2e6, N),
             R1=RNG.uniform(0, 1, N), R0=RNG.uniform(0, 1, N))
    _both(stage.residual_terms, c, ("Mu", "c", "KT", "src", "b"))
    _both(stage.scale_terms, c, ("aMu", "c", "aKT", "src", "b"))
    _both(stage.newton_diagonal, c, ("qW", "jac", "slope"))
    _both(stage.capped_trapezoid, c, ("lam", "cp", "rate"))
    _both(stage.reacting_trapezoid_rhs, c, ("Mu", "c", "KT", "qW", "R1", "R0"))
    _both(stage.bdf2_extrapolation, c, ("lam", "R0"))
    # the cap binds somewhere, and is never passed
    capped = stage.capped_trapezoid(c["lam"], c["cp"], c["rate"])
    assert (capped == 1.0).any() and (capped <= 1.0).all()


def test_reacting_substep_formulas():
    """The reacting march's sub-step rules (femhotspot.grain.reaction: the sub-step and
    its floor, acceptance, the threshold's first crossing and its time), numpy's and the
    kernel's alike, with NaN ratios and forced steps among them."""
    from femhotspot.grain import reaction

    total = RNG.uniform(0.5, 2.0, N)
    ratio = RNG.uniform(0, 2, N)
    ratio[::17] = np.nan
    cross = np.where(RNG.uniform(size=N) < 0.3, 0.5, np.nan)
    c = dict(h=np.where(RNG.uniform(size=N) < 0.2, 1e-12, RNG.uniform(0, 1, N)),
             total=total, done=total * RNG.uniform(0, 1, N), ratio=ratio,
             failed=RNG.uniform(size=N) < 0.2, forced=RNG.uniform(size=N) < 0.2,
             finite=RNG.uniform(size=N) < 0.9, cross=cross, m0=RNG.uniform(0, 1, N),
             m1=RNG.uniform(0, 1, N), thr=np.full(N, 0.5), hh=RNG.uniform(0, 0.1, N))
    _both(reaction.substep, c, ("h", "total", "done"))
    _both(reaction.accepted, c, ("failed", "ratio", "forced", "finite"))
    _both(reaction.first_crossing, c, ("cross", "m0", "m1", "thr"))
    _both(reaction.crossing_time, c, ("m0", "m1", "thr", "done", "hh", "total"))
    hh, forced = reaction.substep(c["h"], total, c["done"])
    assert forced.any() and (~forced).any() and (hh <= total - c["done"] + 1e-300).all()
    ok = reaction.accepted(c["failed"], ratio, c["forced"], c["finite"])
    assert ok.any() and not ok[np.isnan(ratio)].any()
