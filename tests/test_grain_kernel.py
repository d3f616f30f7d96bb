"""The compiled inert grain march (femhotspot/grain/_kernel.py) against the numpy march.

The kernel runs the numpy march's operations in the same order (the band solves are
the algorithms of LAPACK dgtsv and dgbsv), so the two agree to round-off; only the
residual norms are summed in another order, and they decide when a Newton iteration
has converged, never a value.  A different decision would show as a difference of the
order of the solve's tolerance (1e-12 relative), so that is the bound asserted on every
march array, relative to the array's largest value; the ledger errors are themselves
relative energy differences at round-off level (~1e-14), so theirs is 1e-12 absolute.
Seen: P1 and FD identical to the bit; P2 within 2e-13 (its LU is dgbsv's algorithm,
but OpenBLAS runs its own kernels for the rank-one updates).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import InputError, coupling
from femhotspot.config import HotspotNumerics
from femhotspot.grain import Enthalpy, build
from femhotspot.grain.reaction import Reaction, react, react_backend
from femhotspot.material.kinetics import KINETICS
from femhotspot.steady.bulk import integrate_bulk

pytest.importorskip("numba")
from femhotspot.grain import _kernel  # noqa: E402  (needs numba)

# its module-scoped fixtures are costly: one worker runs the whole file
pytestmark = pytest.mark.xdist_group("test_grain_kernel")

CV = fh.HMX.solid.Cv


@pytest.fixture(scope="module")
def waves():
    return {"subsonic": integrate_bulk(D=748.2), "supersonic": integrate_bulk(D=3500.0)}


def _agree(a, b):
    assert a.info["steps"] == b.info["steps"]
    assert a.info["nonlinear_iterations"] == b.info["nonlinear_iterations"]
    for key, x in a.arrays.items():
        x, y = np.asarray(x, float), np.asarray(b.arrays[key], float)
        assert x.shape == y.shape, key
        scale = 1.0 if key.endswith("energy_error") else max(float(np.max(np.abs(x))),
                                                                 1e-300)
        assert float(np.max(np.abs(x - y))) <= 1e-12 * scale, key


@pytest.mark.parametrize("wave,opts", [
    ("subsonic", dict(model="fem", nr=40)),
    ("subsonic", dict(model="fd", nr=40)),
    ("supersonic", dict(model="fem", nr=40)),
    ("subsonic", dict(model="fem", nr=40, melting=False)),
    ("subsonic", dict(model="fem", nr=40, splitting="lie", scheme="euler")),
    ("supersonic", dict(model="fd", nr=40, scheme="euler")),
    ("subsonic", dict(model="fem", element="P2", nr=40)),
    ("supersonic", dict(model="fem", element="P2", nr=40, splitting="lie", scheme="euler")),
    ("subsonic", dict(model="fem", element="P2", nr=40, melting=False)),
], ids=["P1", "FD", "P1-shock", "no-melting", "lie-euler", "FD-euler-shock", "P2",
        "P2-lie-euler-shock", "P2-no-melting"])
def test_compiled_march_matches_numpy(waves, wave, opts):
    hs = HotspotNumerics(**opts)
    a = coupling.march(waves[wave], hs, backend="numpy")
    b = coupling.march(waves[wave], hs, backend="numba")
    _agree(a, b)
    if hs.melting:  # the case exercises the melting Newton, not only the linear solve
        assert a.arrays["march_liquid_fraction"].max() > 0.0


def test_a_failed_stage_falls_back_to_the_numpy_step(waves, monkeypatch):
    """A stage the kernel cannot converge hands its step to the numpy path (which
    retries it with halved steps) and the kernel resumes after it."""
    hs = HotspotNumerics(model="fem", nr=40)
    ref = coupling.march(waves["subsonic"], hs, backend="numba")
    real = _kernel.march_inert
    fails = {17, 300, 301}       # inside a chunk, and twice in a row
    seen = []

    class Fake:
        OK, FAILED = _kernel.OK, _kernel.FAILED

        @staticmethod
        def march_inert(u, k0, k1, *args):
            stop = min([k for k in fails if k0 <= k < k1], default=k1)
            code, k, it, best = real(u, k0, stop, *args)
            if stop < k1:
                seen.append(stop)
                return _kernel.FAILED, stop, it, best
            return code, k, it, best

    monkeypatch.setattr(coupling, "_march_kernel", lambda *a: Fake)
    got = coupling.march(waves["subsonic"], hs)
    assert sorted(seen) == sorted(fails)
    _agree(ref, got)


def test_backend_choices():
    sol = integrate_bulk(D=3500.0)
    with pytest.raises(InputError, match="backend = 'gpu'"):
        coupling.march(sol, HotspotNumerics(nr=20), backend="gpu")
    model = build("fem", 20, "P1")
    # a reacting march loops in Python; its steps are compiled in react()
    assert coupling._march_kernel(model, True, "numba") is None
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5)
    assert react_backend(model.lumped(), law) == "numba"
    assert react_backend(model.lumped(), law, backend="numpy") == "numpy"
    cvt = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5, heat_capacity="hmx-eoslib")
    assert react_backend(model.lumped(), cvt) == "numpy"
    with pytest.raises(InputError, match="grain backend = 'numba'.*constant heat capacity"):
        react_backend(model.lumped(), cvt, backend="numba")
    assert coupling.march(sol, HotspotNumerics(nr=10, element="P2")).info[
        "grain_backend"] == "numba"


# ------------------------------------------------------------------ reacting grain
# The compiled reacting march (_kernel.react_batch) takes the numpy loop's sub-steps with
# the same jitable formulas; seen: identical to the bit on every case below (P2's band
# LU may differ at round-off, see the module docstring), so the bound is the solve's
# tolerance as above, and the step sequences (sub-steps, rejections, iterations) must
# be the same.

def _hot_spot(model, nr, element, T_hot=1100.0, sh=0.3, held=False, melting=True):
    rm = build(model, nr, element).lumped()
    if held:
        rm = rm.held_outer()
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5, melting=melting)
    u = np.where(rm.s <= sh, float(law.enthalpy(T_hot)), 0.0)
    return rm, law, u


@pytest.mark.parametrize("case", [
    dict(model="fem", element="P1", kin={}, crit="local"),
    dict(model="fd", element="P1", kin={"order": 0.5}, crit="mass", thr=0.02,
         ignites=False),
    dict(model="fem", element="P1", kin={}, crit="mass", thr=0.01),
    dict(model="fem", element="P2", kin={"order": 0.0}, crit="runaway", thr=1500.0),
    dict(model="fem", element="P1", kin={"m": 1.0, "seed": 1e-2}, crit="local",
         ignites=False),
    dict(model="fem", element="P1", kin={}, crit="local", held=True, T_hot=1300.0, sh=0.1,
         ignites=False),
    dict(model="fem", element="P1", kin={}, crit="local", scheme="euler"),
    dict(model="fd", element="P1", kin={"order": 2.0}, crit="local", melting=False),
    dict(model="fem", element="P1", kin={}, crit="local", stop=False, T_hot=1000.0),
], ids=["P1-local", "FD-order-half-mass-quench", "P1-mass", "P2-order0-runaway", "autocatalytic",
        "held-quench", "euler", "FD-order2-no-melting", "no-stop"])
def test_compiled_reaction_matches_numpy(case):
    rm, law, u = _hot_spot(case["model"], 24, case["element"], case.get("T_hot", 1100.0),
                           case.get("sh", 0.3), case.get("held", False),
                           case.get("melting", True))
    kin = KINETICS["henson"].replace(**case["kin"])
    rx = Reaction.from_kinetics(kin, CV, criterion=case["crit"],
                                threshold=case.get("thr", 0.5))
    # a batch: three spheres with their own steps and thresholds (each is marched on
    # its own by both paths)
    U = np.array([u, 0.8 * u, 1.1 * u])
    L = np.zeros_like(U)
    dtau = np.array([0.02, 0.04, 0.01])      # t = tau 2e-5 s: ignition in ~20 calls
    thr = rx.threshold * np.array([1.0, 0.9, 1.05])
    kw = dict(scheme=case.get("scheme", "trbdf2"), stop=case.get("stop", True),
              threshold=thr)
    out = {}
    for be in ("numpy", "numba"):
        uu, ll = U.copy(), L.copy()
        h0, infos = dtau.copy(), []
        going = np.ones(3, bool)
        for _ in range(40):
            # a sphere stops at its ignition, as in the solvers (its runaway is not
            # followed)
            i = np.nonzero(going)[0]
            if i.size == 0:
                break
            kw["threshold"] = thr[i]
            uu[i], ll[i], info = react(rm, uu[i], ll[i], dtau[i], 2e-5, law, rx, h0=h0[i],
                                       backend=be, **kw)
            h0[i] = info.h_last
            going[i[np.isfinite(info.cross)]] = False
            infos.append(info)
        out[be] = uu, ll, infos
    (ua, la, ia), (ub, lb, ib) = out["numpy"], out["numba"]
    assert float(np.max(np.abs(ua - ub))) <= 1e-12 * float(np.max(np.abs(ua)))
    assert float(np.max(np.abs(la - lb))) <= 1e-12
    # the next step size follows the step's largest ratio, a lambda increment over
    # dlambda: its round-off is the fields' (1e-12 of lambda) over the increment, which
    # for P2 at the start of the order-0 runaway case is ~1e-6 of lambda: there the
    # numpy path's LAPACK band LU (OpenBLAS, whose DGER fuses multiply-adds on some
    # CPUs, e.g. AMD EPYC) and the kernel's restatement round differently (seen:
    # 1e-6 relative in h_last); the tridiagonal solves have no BLAS and agree to 1e-10
    h_rtol = 1e-10 if case["element"] == "P1" else 1e-5
    for a, b in zip(ia, ib):
        assert (a.substeps, a.rejected, a.forced, a.iterations) == (
            b.substeps, b.rejected, b.forced, b.iterations)
        assert np.array_equal(np.isnan(a.cross), np.isnan(b.cross))
        assert np.allclose(a.cross, b.cross, rtol=1e-10, equal_nan=True)
        assert np.array_equal(a.cross_node, b.cross_node)
        assert np.allclose(a.h_last, b.h_last, rtol=h_rtol)
        assert np.allclose(a.done, b.done, rtol=1e-12)
    # the cases exercise what they name: the chemistry ran, the step control acted
    assert la.max() > 1e-3 and sum(i.substeps for i in ia) > 3 * len(ia)
    if case.get("stop", True) and case.get("ignites", True):
        assert any(np.isfinite(i.cross).any() for i in ia)


def test_a_sphere_the_reaction_kernel_returns_is_redone_by_numpy(monkeypatch):
    """A sphere the kernel hands back (REDO: a burn-out at the smallest sub-step or a
    singular stage, both rare) is redone by the numpy loop from its starting state,
    and the batch's result is the numpy one."""
    rm, law, u = _hot_spot("fem", 24, "P1")
    rx = Reaction.from_kinetics(KINETICS["henson"], CV)
    U = np.array([u, 0.9 * u, 1.1 * u])
    L = np.zeros_like(U)
    ref = react(rm, U, L, 1.0, 2e-5, law, rx, stop=True, backend="numpy")
    from femhotspot.grain import _react_kernel

    real = _react_kernel.react_batch

    def flaky(*args):
        U, LAM, h = args[6], args[7], args[10]
        keep = U[1].copy(), LAM[1].copy(), h[1]
        real(*args)
        # as if sphere 1 had failed: the kernel leaves such a row as it was
        code, counts, cross, node, done = args[-5:]
        code[1] = _react_kernel.REDO
        U[1], LAM[1], h[1] = keep
        counts[1], cross[1], node[1], done[1] = 0, np.nan, -1, 0.0

    from types import SimpleNamespace

    Fake = SimpleNamespace(**{k: getattr(_react_kernel, k) for k in _react_kernel.__all__})
    Fake.react_batch = flaky

    from femhotspot.grain import reaction
    monkeypatch.setattr(reaction, "_react_kernel", lambda *a: Fake)
    got = react(rm, U, L, 1.0, 2e-5, law, rx, stop=True)
    assert np.isfinite(ref[2].cross).any() and ref[2].substeps > 30
    # the redone sphere is the numpy march from its starting state, to the bit; the
    # kernel's spheres agree with numpy to round-off (numpy's SIMD exp and the
    # compiled one may round apart, e.g. on AMD EPYC)
    assert np.array_equal(ref[0][1], got[0][1]) and np.array_equal(ref[1][1], got[1][1])
    assert float(np.max(np.abs(ref[0] - got[0]))) <= 1e-12 * float(np.max(np.abs(ref[0])))
    assert float(np.max(np.abs(ref[1] - got[1]))) <= 1e-12
    assert ref[2].substeps == got[2].substeps
    assert np.array_equal(np.isnan(ref[2].cross), np.isnan(got[2].cross))
    assert np.array_equal(ref[2].cross[1], got[2].cross[1], equal_nan=True)
    assert np.allclose(ref[2].cross, got[2].cross, rtol=1e-10, equal_nan=True)


def test_the_reacting_wave_runs_compiled_and_matches_numpy():
    """A reacting coupled wave (Henson, 300 m/s) through both grain backends: the same
    march to round-off, and the march says which backend ran."""
    mat = fh.HMX.replace(kinetics=KINETICS["henson"])
    bulk = integrate_bulk(up=300.0, material=mat)
    hs = HotspotNumerics(nr=24)
    ra = coupling.march(bulk, hs, backend="numpy")
    rb = coupling.march(bulk, hs, backend="numba")
    assert (ra.info["grain_backend"], rb.info["grain_backend"]) == ("numpy", "numba")
    assert ra.info["ignited"] and rb.info["ignited"]
    assert rb.info["t_ignition"] == pytest.approx(ra.info["t_ignition"], rel=1e-12)
    assert rb.info["chem_substeps"] == ra.info["chem_substeps"]
    _agree(ra, rb)
    # a Lindemann Tm changes the melting point per step, each one scalar: still compiled
    rl = coupling.march(bulk, HotspotNumerics(nr=12, melting_law="lindemann"))
    assert rl.info["grain_backend"] == "numba" and rl.info["ignited"]


def test_a_changed_source_drops_the_numba_cache(tmp_path):
    """numba checks only a kernel's own file; a jitable formula edited in another
    module must not leave the old machine code cached (femhotspot._jit.refresh_cache)."""
    from femhotspot._jit import refresh_cache

    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "formula.py").write_text("def f(x):\n    return x\n")
    (pkg / "sub" / "kernel.py").write_text("from ..formula import f\n")
    cached = pkg / "sub" / "__pycache__" / "kernel.k-1.py311.nbi"
    cached.write_bytes(b"old")
    assert refresh_cache(pkg) and not cached.exists()          # no stamp yet
    cached.write_bytes(b"new")
    assert not refresh_cache(pkg) and cached.exists()          # unchanged sources
    (pkg / "formula.py").write_text("def f(x):\n    return 2 * x\n")
    assert refresh_cache(pkg) and not cached.exists()          # the formula changed
    assert not refresh_cache(pkg)


@functools.cache
def _compiled_step():
    """stage.step compiled on the band tuples and the melting law's numbers (once for
    both elements: their bands differ in size only)."""
    from numba import njit

    from femhotspot.grain import stage

    @njit
    def compiled(Mab, Kab, theta, dtau, trbdf2, Ts0, um, lat):
        ops = (Mab, Kab, np.abs(Mab), np.abs(Kab))
        return stage.step(ops, (True, Ts0, um, lat), theta, dtau, trbdf2, 1e-12)

    return compiled


@pytest.mark.parametrize("element", ["P1", "P2"])
def test_the_stage_module_runs_compiled_on_a_batch_as_from_python(element):
    """femhotspot.grain.stage is the one copy of the conduction step: run from Python on
    the model and the law, and compiled on the band tuples and the melting law's
    numbers, a batch of spheres (solid, a melting surface, a hot liquid shell, with
    steps of 1e-3, 0.05 and 0.5 in tau: the long one stalls Newton and takes the
    Chernoff relaxation, which may not finish in its 300 iterations, whereupon the
    caller halves the step) makes the same decisions (iterations, failed spheres) and
    the same fields, to the solve's tolerance (1e-12 relative) and to the bit where the
    band solve is dgtsv's (P1)."""
    from femhotspot.grain import stage

    m = build("fem", 30, element=element)
    law = Enthalpy(300.0, CV, 550.0, 2.1e5, True)
    um, lat = law.theta_melt, law.latent
    s = m.s
    theta = np.stack([0.5 * um + 20.0 * s ** 2,
                      np.where(s > 0.8, um + 0.5 * lat, 0.9 * um),
                      np.where(s > 0.6, um + 1.5 * lat, 0.2 * um)])
    dtau = np.array([1e-3, 0.05, 0.5])

    compiled = _compiled_step()
    relaxed = []
    for trbdf2 in (True, False):
        ref, it_ref, f_ref = stage.step(m, law, theta, dtau, trbdf2, 1e-12)
        out, it, f = compiled(m.M.ab, m.K.ab, theta, dtau, trbdf2, law.Ts0, um, lat)
        assert it == it_ref and (f == f_ref).all() and not f_ref[:2].any()
        tol = 0.0 if element == "P1" else 1e-12 * np.abs(ref).max()
        assert np.abs(out - ref).max() <= tol
        # Newton takes at most 40 iterations a stage: beyond, the relaxation ran
        relaxed.append(it_ref > 40 * (2 if trbdf2 else 1))
    assert any(relaxed)
