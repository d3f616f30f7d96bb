"""Rate laws compiled and by name (issue 32 item 2).

Every shipped law and a law of one's own written as compiled functions
(:class:`~femhotspot.grain.compiled.CompiledRate`) run in the compiled reacting kernel
(:mod:`femhotspot.grain._react_kernel`) and agree with the numpy path to round-off,
with the same step sequences; ``kinetics.law`` names a law in a configuration (the
shipped ones, and one registered with :func:`~femhotspot.grain.rates.register_law`),
and each named law is the law object of the same numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.config import RunConfig, apply_overrides, load_config
from femhotspot.errors import InputError
from femhotspot.grain import Enthalpy, build
from femhotspot.grain.compiled import CompiledRate
from femhotspot.grain.rates import (
    MCGUIRE_TARVER_Q,
    ActivationVolumeRate,
    SequentialRate,
    law_of,
    register_law,
)
from femhotspot.grain.reaction import Reaction, react, react_backend, with_rate_law
from femhotspot.material.kinetics import KINETICS, LAW_BUILDERS, LAWS

pytest.importorskip("numba")
pytestmark = pytest.mark.xdist_group("test_grain_kernel")    # one compilation per worker

CV = 1500.0
KIN = KINETICS["henson"]


# a first-order Arrhenius law written by hand, as a user would: three scalar functions
def _rate(T, lam, p):
    return math.exp(p[0] - p[1] / max(T, 1.0)) * max(1.0 - lam, 0.0)


def _rate_dT(T, lam, p):
    return math.exp(p[0] - p[1] / max(T, 1.0)) * max(1.0 - lam, 0.0) * p[1] / max(T, 1.0) ** 2


def _rate_dlam(T, lam, p):
    return -math.exp(p[0] - p[1] / max(T, 1.0)) if lam < 1.0 else 0.0


def _by_hand(lnZ=KIN.lnZ, Ta=KIN.T_activation):
    return CompiledRate(_rate, _rate_dT, _rate_dlam, params=(lnZ, Ta), name="by-hand")


LAWS_UNDER_TEST = {
    "activation-volume": ActivationVolumeRate(lnZ=KIN.lnZ, Ta=KIN.T_activation, dV=-2e-6),
    "two-steps": SequentialRate(lnZ=(KIN.lnZ, KIN.lnZ + 1.0),
                                Ta=(KIN.T_activation, 0.9 * KIN.T_activation),
                                heat=(0.3, 0.7)),
    "mcguire-tarver": SequentialRate.mcguire_tarver(),
    "compiled-by-hand": _by_hand(),
}


def _hot_spot(T_hot=1100.0, sh=0.3):
    rm = build("fem", 24, "P1").lumped()
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5)
    return rm, law, np.where(rm.s <= sh, float(law.enthalpy(T_hot)), 0.0)


@pytest.mark.parametrize("name", list(LAWS_UNDER_TEST))
def test_every_law_runs_compiled_and_matches_numpy(name):
    """A batch of three hot spots with their own steps, thresholds and pressures,
    marched to ignition by both paths: the same sub-steps and rejections, fields equal
    to 1e-12 (the implicit solves' tolerance), crossings to 1e-10."""
    rl = LAWS_UNDER_TEST[name]
    q_kin = KIN.replace(Q=MCGUIRE_TARVER_Q) if name == "mcguire-tarver" else KIN
    rx = with_rate_law(Reaction.from_kinetics(q_kin, CV, criterion="local"), rl)
    rm, law, u = _hot_spot(1300.0 if name == "mcguire-tarver" else 1100.0)
    assert react_backend(rm, law, rate_law=rx.rate_law) == "numba"
    p = rl.n_progress
    U = np.array([u, 0.8 * u, 1.1 * u])
    L = np.zeros(U.shape + ((p,) if p > 1 else ()))
    dtau = np.array([0.02, 0.04, 0.01])
    thr = 0.5 * np.array([1.0, 0.9, 1.05])
    P = np.array([1e9, 2e9, 3e9])
    out = {}
    for be in ("numpy", "numba"):
        uu, ll = U.copy(), L.copy()
        h0, infos = dtau.copy(), []
        going = np.ones(3, bool)
        for _ in range(400):
            i = np.nonzero(going)[0]
            if i.size == 0:
                break
            uu[i], ll[i], info = react(rm, uu[i], ll[i], dtau[i], 2e-5, law, rx, h0=h0[i],
                                       backend=be, stop=True, threshold=thr[i],
                                       pressure=P[i])
            h0[i] = info.h_last
            going[i[np.isfinite(info.cross)]] = False
            infos.append(info)
        out[be] = uu, ll, infos
    (ua, la, ia), (ub, lb, ib) = out["numpy"], out["numba"]
    # one variable: the same operations (1e-12, the stages' tolerance; seen 1e-14).  A
    # chain's three exponentials round apart by an ulp (numpy's SIMD exp against the
    # compiled one; its node formulas agree to 2e-16), and the runaway amplifies what
    # enters before it by exp(Ta_3 (1/T_hot - 1/T_end)) ~ e^8 over ~600 sub-steps
    # (1300 -> 3400 K, McGuire-Tarver's last step): ~1e-11, so 1e-10 (seen 6e-12)
    tol = 1e-12 if p == 1 else 1e-10
    assert float(np.max(np.abs(ua - ub))) <= tol * float(np.max(np.abs(ua)))
    assert float(np.max(np.abs(la - lb))) <= tol
    for a, b in zip(ia, ib):
        assert (a.substeps, a.rejected, a.forced) == (b.substeps, b.rejected, b.forced)
        assert np.array_equal(np.isnan(a.cross), np.isnan(b.cross))
        assert np.allclose(a.cross, b.cross, rtol=1e-10, equal_nan=True)
        assert np.array_equal(a.cross_node, b.cross_node)
    # the cases do what they name: a sphere ignited (the colder ones may quench),
    # through many sub-steps
    assert going.sum() < 3 and sum(i.substeps for i in ia) > 30


def test_a_compiled_law_of_ones_own_is_the_arrhenius_law():
    """The hand-written first-order law (Newton's local solve) against the shipped
    closed form: the same ignition to 1e-9 relative, and it ran compiled."""
    kw = dict(T_hot=1000.0, r_hot=3e-6, R=20e-6, nr=40, kinetics="henson")
    ref = fh.hotspot_ignition(**kw)
    own = fh.hotspot_ignition(**kw, rate_law=_by_hand())
    assert ref.ignited and own.ignited
    assert own.t_ignition == pytest.approx(ref.t_ignition, rel=1e-9)
    assert np.max(np.abs(own.T - ref.T)) <= 1e-6 * ref.T.max()
    rm = build("fem", 40, "P1").lumped()
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5)
    checked = with_rate_law(Reaction.from_kinetics(KIN, CV), _by_hand()).rate_law
    assert type(checked).__name__ == "CheckedRateLaw"
    assert react_backend(rm, law, rate_law=checked) == "numba"


def test_a_compiled_law_travels_to_another_process():
    """A CompiledRate pickles (for a process pool or a Dask worker) without its
    machine code, and compiles it again where it lands: the same rates."""
    import pickle

    law = _by_hand()
    law.c_function()
    back = pickle.loads(pickle.dumps(law))
    assert back == law and back._c is None
    T, lam = np.array([900.0, 1500.0]), np.array([0.0, 0.4])
    assert np.array_equal(back.rate(T, lam), law.rate(T, lam))


def test_a_compiled_law_says_what_is_wrong_with_it():
    def negative(T, lam, p):
        return -1.0

    def uncompilable(T, lam, p):
        return np.linalg.eig(p)[0][0]

    bad = CompiledRate(negative, _rate_dT, _rate_dlam, params=(1.0,), name="negative")
    # the kernel hands such a sphere back, and the checked numpy path names the fault
    with pytest.raises(InputError, match=r"negative.*rate\(\) returned -1 < 0"):
        fh.hotspot_ignition(1000.0, 3e-6, 20e-6, nr=12, rate_law=bad)
    with pytest.raises(InputError, match="numba cannot compile its functions"):
        CompiledRate(uncompilable, _rate_dT, _rate_dlam).c_function()
    with pytest.raises(InputError, match="params = .* must be finite"):
        CompiledRate(_rate, _rate_dT, _rate_dlam, params=(1.0, math.nan))
    with pytest.raises(InputError, match="rate_dT = 3 must be a function"):
        CompiledRate(_rate, 3, _rate_dlam)


# ------------------------------------------------------------------ laws by name

def _cfg(**kinetics):
    return RunConfig.from_dict({"kinetics": {"preset": "henson", **kinetics}})


def test_a_law_named_in_the_configuration_is_the_law_object():
    """kinetics.law builds the law of the same numbers: each run by name equals the run
    with the object, to the bit."""
    kw = dict(T_hot=1000.0, r_hot=3e-6, R=20e-6, nr=30)
    av = _cfg(law="activation-volume", dV=4e-6).kinetics
    assert law_of(av) == ActivationVolumeRate(lnZ=KIN.lnZ, Ta=KIN.T_activation, dV=4e-6)
    a = fh.hotspot_ignition(**kw, kinetics=av, pressure=2e9)
    b = fh.hotspot_ignition(**kw, kinetics="henson", pressure=2e9,
                            rate_law=ActivationVolumeRate(KIN.lnZ, KIN.T_activation, 4e-6))
    assert a.ignited and a.t_ignition == b.t_ignition and np.array_equal(a.T, b.T)
    mt = apply_overrides(load_config(None), ["kinetics.preset=mcguire-tarver"]).kinetics
    assert law_of(mt) == SequentialRate.mcguire_tarver() and mt.Q == MCGUIRE_TARVER_Q
    a = fh.hotspot_ignition(**{**kw, "T_hot": 1400.0}, kinetics=mt)
    b = fh.hotspot_ignition(**{**kw, "T_hot": 1400.0}, kinetics=KIN.replace(
        Q=MCGUIRE_TARVER_Q), rate_law=SequentialRate.mcguire_tarver())
    assert a.ignited and a.t_ignition == b.t_ignition
    seq = _cfg(law="sequential", steps_lnZ=[30.0, 28.0], steps_E=[1.5e5, 1.4e5],
               steps_heat=[0.4, 0.6]).kinetics
    assert law_of(seq) == SequentialRate((30.0, 28.0), (1.5e5 / fh.material.kinetics.RGAS,
                                                        1.4e5 / fh.material.kinetics.RGAS),
                                         (0.4, 0.6))
    # a steady wave by configuration: the law acts in its grains, the TOML round-trips
    cfg = apply_overrides(load_config(None), ["kinetics.preset=henson",
                                              "kinetics.law=activation-volume",
                                              "kinetics.dV=4e-6", "wave.up=400",
                                              "hotspot.nr=20"])
    assert RunConfig.from_dict(cfg.to_dict()) == cfg
    r = fh.solve(cfg)
    ref = fh.solve(apply_overrides(cfg, ["kinetics.law=none", "kinetics.dV=none"]))
    assert r.summary()["T_peak"] != ref.summary()["T_peak"]
    # an unset law leaves a configuration's TOML (and a sweep's case ids) as it was
    assert "law" not in load_config(None).to_dict()["kinetics"]


@pytest.mark.parametrize("kinetics,match", [
    (dict(law="activation-volum"), "did you mean 'activation-volume'"),
    (dict(law="activation-volume"), "needs kinetics.dV"),
    (dict(dV=1e-6), "kinetics.dV is set, and only law 'activation-volume' reads it"),
    (dict(law="sequential", steps_lnZ=[1.0, 2.0], steps_E=[1e5], steps_heat=[0.5, 0.5]),
     "have 2, 1, 2 values"),
    (dict(law="sequential", steps_lnZ=[1.0, 2.0], steps_E=[1e5, 1e5],
          steps_heat=[0.5, 0.6]), "sums to 1.1"),
    (dict(law="sequential", steps_lnZ=[1.0, "a"], steps_E=[1e5, 1e5],
          steps_heat=[0.5, 0.5]), "steps_lnZ = .* must be a list of finite numbers"),
    (dict(law="activation-volume", dV=1e-6, m=1.0, seed=0.1),
     "autocatalytic factor is part of the 'arrhenius' law only"),
    (dict(law_params=[1.0]), "law_params is set"),
])
def test_a_bad_named_law_is_refused_with_its_key(kinetics, match):
    with pytest.raises(InputError, match=match):
        _cfg(**kinetics)


def test_a_registered_law_of_ones_own_runs_by_name():
    """register_law("by-hand", build): kinetics.law = "by-hand" with law_params runs the
    compiled law the builder makes, as the same object given directly."""
    register_law("by-hand", lambda kin: _by_hand(*kin.law_params), "hand-written Arrhenius")
    try:
        assert "by-hand" in LAWS
        kin = _cfg(law="by-hand", law_params=[KIN.lnZ, KIN.T_activation]).kinetics
        kw = dict(T_hot=1000.0, r_hot=3e-6, R=20e-6, nr=30)
        a = fh.hotspot_ignition(**kw, kinetics=kin)
        b = fh.hotspot_ignition(**kw, kinetics="henson", rate_law=_by_hand())
        assert a.ignited and a.t_ignition == b.t_ignition
        register_law("broken", lambda kin: 3.0)
        with pytest.raises(InputError, match="rate law 'broken': its builder returned 3.0"):
            fh.hotspot_ignition(**kw, kinetics=_cfg(law="broken").kinetics)
        with pytest.raises(InputError, match="is a shipped law"):
            register_law("sequential", lambda kin: None)
    finally:
        for name in ("by-hand", "broken"):
            LAWS.pop(name, None)
            LAW_BUILDERS.pop(name, None)
