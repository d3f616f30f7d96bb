"""The steady bulk wave's fast paths: the compiled right-hand side, the BDF whose
back-substitution calls LAPACK directly, and the vectorised dense output.

Each computes what the plain path computes, so the tolerances are round-off: the
compiled right-hand side evaluates the same formulas (femhotspot.steady.bulk.rhs_terms) and
the BDF back-substitution is the routine scipy.linalg.lu_solve calls, so the integrated
waves must agree to 1e-13 relative with the same solver steps (seen: to the bit); the
vectorised dense output sums the interpolating polynomial in another order than SciPy
(seen: 2e-16 relative), bounded here by 1e-14.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import femhotspot as fh
from femhotspot import HMX, InputError
from femhotspot.steady.bulk import _BDF, _eval_table, integrate_bulk

numba = pytest.importorskip("numba")


def _close(a, b, rel):
    scale = np.maximum(np.max(np.abs(a), axis=-1, keepdims=True), 1e-300)
    return float(np.max(np.abs(a - b) / scale)) <= rel


# "stiff": Omega 30x the default (omega = 1e6 takes ~560k right-hand sides, 90 s even
# compiled: BDF's step is limited there; 3e5 keeps the stiffness at 0.4 s)
@pytest.mark.parametrize("kw", [dict(D=748.2), dict(D=3500.0), dict(up=300.0, omega=3e5)],
                         ids=["subsonic", "supersonic", "stiff"])
def test_compiled_rhs_integrates_the_same_wave(kw, monkeypatch):
    from femhotspot.steady import bulk

    monkeypatch.setattr(bulk, "BDF_BACKEND", "scipy")     # SciPy's BDF both times
    a = integrate_bulk(**kw, backend="numpy")
    b = integrate_bulk(**kw, backend="numba")
    assert a.nfev == b.nfev and a.xi_star.size == b.xi_star.size
    assert _close(a.xi_star, b.xi_star, 1e-13) and _close(a.y, b.y, 1e-13)
    fa, fb = a.fields(), b.fields()          # the rates come from the same right-hand side
    for key in ("dEc_dt", "dEp_dt", "dWp_dt", "T_bulk", "Ps"):
        assert _close(fa[key], fb[key], 1e-13), key


def test_direct_lapack_bdf_takes_scipys_steps():
    """A stiff test problem (Robertson) with the stock BDF and with _BDF."""
    def f(t, y):
        return np.array([-0.04 * y[0] + 1e4 * y[1] * y[2],
                         0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
                         3e7 * y[1] ** 2])

    kw = dict(t_span=(0.0, 1e5), y0=[1.0, 0.0, 0.0], rtol=1e-8, atol=1e-12)
    a = solve_ivp(f, method="BDF", **kw)
    b = solve_ivp(f, method=_BDF, **kw)
    assert a.success and b.success and a.t.size == b.t.size > 100
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.y, b.y)


@pytest.mark.parametrize("kw", [dict(D=748.2), dict(D=3500.0), dict(up=300.0, omega=3e5),
                                dict(D=1500.0, phi0=0.7)],
                         ids=["subsonic", "supersonic", "stiff", "phi0-0.7"])
def test_compiled_bdf_is_scipys(kw, monkeypatch):
    """The compiled BDF (steady/_bdf_kernel.py) against SciPy's, the same compiled
    right-hand side: SciPy's steps (the first 10 to 1e-10: the algorithm, not merely
    another integrator at the same tolerance; later steps drift apart by round-off
    in the order and step choices, as SciPy's own do between BLAS builds: seen from
    step 32-36 with SciPy 1.17, from step 11-26 with SciPy 1.10), and the same
    wave at the ODE tolerance: states on a common grid within 1e-8 of their range
    (rtol 1e-10 per step, accumulated; seen 2.5e-9), the zone length and the reference
    point within 1e-8 (seen 4e-9, 2e-12)."""
    from femhotspot.steady import bulk

    monkeypatch.setattr(bulk, "BDF_BACKEND", "scipy")
    a = integrate_bulk(**kw, backend="numba")
    monkeypatch.setattr(bulk, "BDF_BACKEND", "auto")
    b = integrate_bulk(**kw, backend="numba")
    assert all(getattr(seg[2], "table", None) is not None for seg in b._segments)
    assert _close(a.xi_star[:10], b.xi_star[:10], 1e-10)
    assert abs(b.xi_star.size / a.xi_star.size - 1.0) < 0.02
    xi = np.linspace(max(a.xi_end, b.xi_end), 0.0, 500)
    ya, yb = a.state(xi), b.state(xi)
    rng = np.ptp(ya, axis=1)
    assert np.all(np.max(np.abs(ya - yb), axis=1) <= 1e-8 * rng)
    assert b.zone_length(0.999) == pytest.approx(a.zone_length(0.999), rel=1e-8)
    assert b.xi_reference == pytest.approx(a.xi_reference, rel=1e-8)
    # the compiled dense output passes through its own accepted states
    for _, _, ode in b._segments:
        pts = ode.ts[1:-1]
        inside = b.state(pts * b.scales.length)
        idx = np.searchsorted(-b.xi_star, -pts)
        assert _close(inside, b.y[:, idx], 1e-12)


@pytest.mark.parametrize("D", [748.2, 3500.0])
def test_vectorised_dense_output_is_scipys(D, monkeypatch):
    from femhotspot.steady import bulk

    monkeypatch.setattr(bulk, "BDF_BACKEND", "scipy")     # SciPy's interpolants
    sol = integrate_bulk(D=D)
    assert all(t is not None for t in sol._tables)
    rng = np.random.default_rng(7)
    for (lo, hi, ode), table in zip(sol._segments, sol._tables):
        # the steps' own points (boundaries pick the segment SciPy picks) and random ones
        xs = np.concatenate([ode.ts, rng.uniform(hi, lo, 500)])
        assert _close(_eval_table(table, ode, xs), ode(xs), 1e-14)
    # through the public accessor, across the yield point between the two segments
    xi = np.linspace(sol.xi_end, 0.0, 777)
    ref = np.empty((5, xi.size))
    for i, x in enumerate(xi / sol.scales.length):
        for lo, hi, ode in sol._segments:
            if hi <= x <= lo:
                ref[:, i] = ode(x)
                break
    assert _close(sol.state(xi), ref, 1e-14)


def test_backend_choices():
    with pytest.raises(InputError, match="bulk backend = 'gpu'"):
        integrate_bulk(D=748.2, backend="gpu")
    mg = HMX.replace(solid=fh.MieGruneisenEOS())
    with pytest.raises(InputError, match="Hayes solid only.*MieGruneisenEOS"):
        integrate_bulk(up=300.0, material=mg, backend="numba")
    assert integrate_bulk(up=300.0, material=mg).nfev > 0       # auto: the Python path
