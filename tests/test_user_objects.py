"""User objects are checked on entry and where they are used (issue 31 item 5; TRIALS
RL*, BD*, TC*): a rate law, boundary or heat capacity of one's own that returns NaN, a
scalar, the wrong shape or a negative rate is an InputError that names it, not a hang
or a silent "not ignited"."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.errors import InputError
from femhotspot.grain import reaction as RX


def ig(**kw):
    a = dict(T_hot=900.0, r_hot=5e-6, R=20e-6, nr=40, kinetics="henson")
    a.update(kw)
    return fh.hotspot_ignition(**a)


class Lin(RX.RateLaw):
    """First-order Arrhenius through the general RateLaw API (Henson's constants)."""

    def __init__(self, lnZ=29.35, Ta=17921.0):
        self.lnZ, self.Ta = lnZ, Ta

    def __repr__(self):
        return f"{type(self).__name__}()"

    def k(self, T):
        return np.exp(self.lnZ - self.Ta / np.maximum(T, 1.0))

    def rate(self, T, lam):
        return self.k(T) * np.maximum(1 - lam, 0)

    def derivative(self, T, lam):
        r = self.rate(T, lam)
        return r * self.Ta / np.maximum(T, 1.0) ** 2, -self.k(T)


class NanRate(Lin):
    def rate(self, T, lam):
        return np.full(np.shape(T), math.nan)


class NegRate(Lin):
    def rate(self, T, lam):
        return -super().rate(T, lam)

    def derivative(self, T, lam):
        a, b = super().derivative(T, lam)
        return -a, -b


class InfRate(Lin):
    def rate(self, T, lam):
        return np.full(np.shape(T), math.inf)


class ShapeRate(Lin):
    def rate(self, T, lam):
        return np.zeros(3)


class ScalarRate(Lin):
    def rate(self, T, lam):
        return 1e3


class RaiseRate(Lin):
    def rate(self, T, lam):
        raise RuntimeError("user rate law broke")


class NoDerivRate(RX.RateLaw):
    def rate(self, T, lam):
        return np.exp(29.35 - 17921.0 / np.maximum(T, 1.0)) * (1 - lam)


class TwoVar(Lin):
    n_progress = 2


class LateNan(Lin):
    def rate(self, T, lam):
        return np.where(T > 1200, math.nan, super().rate(T, lam))


class WrongDerivShape(Lin):
    def derivative(self, T, lam):
        return np.zeros(2), np.zeros(2)


@pytest.mark.parametrize("law, match", [
    (NanRate(), r"NanRate\(\): rate\(\) returned nan at T"),               # RL25 (hung)
    (NegRate(), r"returned -\S+ < 0 at T .*must be >= 0"),                # RL26 (silent)
    (InfRate(), r"rate\(\) returned inf"),                                # RL27
    (ShapeRate(), r"rate\(\) returned shape \(3,\), expected \(1, 41\)"),  # RL28
    (ScalarRate(), r"rate\(\) returned shape \(\), expected \(1, 41\)"),   # RL29 (hung)
    (RaiseRate(), r"rate\(\) raised RuntimeError: user rate law broke at T"),  # RL30
    (NoDerivRate(), r"does not define derivative\(\)"),                   # RL31
    (TwoVar(), r"n_progress = 2"),                                        # RL32
    (LateNan(), r"returned nan at T = 1[2-9]\d\d"),                        # RL33 (hung)
    (WrongDerivShape(), r"derivative \(d rate / dT\)\(\) returned shape \(2,\)"),  # RL34
])
def test_a_bad_user_rate_law_is_named_not_hung(law, match):
    with pytest.raises(InputError, match=match):
        ig(rate_law=law)


def test_a_good_user_rate_law_runs_as_before_through_the_checks():
    """The check changes no number: the general-API law against the shipped one."""
    a, b = ig(rate_law=Lin()), ig(rate_law=RX.ArrheniusRate(29.35, 17921.0))
    assert a.ignited and b.ignited
    assert a.t_ignition == pytest.approx(b.t_ignition, rel=1e-6)


@pytest.mark.parametrize("law", [NanRate(), NegRate()])
def test_the_steady_wave_names_a_bad_law_too(law):
    """RL41/RL42: no result after 240 s before."""
    with pytest.raises(InputError, match="rate law"):
        fh.solve_wave(up=300.0, kinetics="henson", grain="fem", nr=20, rate_law=law)


@pytest.mark.parametrize("kwargs, match", [
    (dict(lnZ=math.nan, Ta=17921.0), r"ArrheniusRate.lnZ = nan must be finite"),   # RL03
    (dict(lnZ=29.35, Ta=-17921.0), r"ArrheniusRate.Ta = -17921.0 must be >= 0"),   # RL04
    (dict(lnZ=29.35, Ta=17921.0, order=-1.0), r"order = -1.0 must be >= 0"),       # RL05
    (dict(lnZ="29.35", Ta=17921.0), r"ArrheniusRate.lnZ must be a number"),        # RL06
    (dict(lnZ=math.inf, Ta=17921.0), r"lnZ = inf must be finite"),                 # RL07
])
def test_arrhenius_rate_checks_its_fields(kwargs, match):
    with pytest.raises(InputError, match=match):
        RX.ArrheniusRate(**kwargs)


def test_the_other_shipped_laws_refuse_text():
    with pytest.raises(InputError, match="SequentialRate.lnZ = '30,31'"):          # RL13
        RX.SequentialRate(lnZ="30,31", Ta=(1e4, 1e4), heat=(0.5, 0.5))
    with pytest.raises(InputError, match="ActivationVolumeRate.lnZ must be a number"):
        RX.ActivationVolumeRate(lnZ="29", Ta=17921.0, dV=1e-6)                      # RL22


def test_reaction_checks_its_law():
    with pytest.raises(InputError, match="law must be a femhotspot.grain.reaction.RateLaw"):
        RX.Reaction(q=1000.0, lnZ=29.0, Ta=1e4, order=1.0, law="x")                 # RL44
    rx = RX.Reaction(q=1000.0, lnZ=29.0, Ta=1e4, order=1.0, law=Lin())
    assert isinstance(rx.law, RX.CheckedRateLaw) and repr(rx.law) == "Lin()"
    shipped = RX.ArrheniusRate(29.0, 1e4)
    assert RX.Reaction(q=1.0, lnZ=29.0, Ta=1e4, order=1.0, law=shipped).law is shipped


# ------------------------------------------------------------------ boundaries
def _sp(right):
    return fh.solve_piston(200.0, 2e-7, right=right, snapshots=5)


def _user_boundary(**attrs):
    from femhotspot.transient.boundary import TRACTION, Boundary

    class B(Boundary):
        kind = TRACTION

        def value(self, t, dt, x, u):
            return 0.0

    for k, v in attrs.items():
        setattr(B, k, v)
    return B()


@pytest.mark.parametrize("attrs, match", [
    (dict(kind=7), r"kind = 7; it must be VELOCITY \(0.*TRACTION \(1"),          # BD33
    (dict(impedance=-1e6), r"impedance = -1000000.0; it must be a finite number >= 0"),  # BD34
    (dict(impedance=math.nan), r"impedance = nan"),                               # BD35
    (dict(constant=math.nan), r"constant = nan; it must be None"),                # BD37
    (dict(kind=True), r"kind = True"),
    (dict(moves="yes"), r"moves = 'yes' must be True or False"),
])
def test_a_user_boundary_is_checked_on_entry(attrs, match):
    with pytest.raises(InputError, match=match):
        _sp(_user_boundary(**attrs))


@pytest.mark.parametrize("right, match", [
    ("traction:-1e12", r"gave -1e\+12 Pa at t = 0 s, a pressure beyond 1e\+11 Pa"),  # BD38
    ("velocity:1e9", r"gave 1e\+09 m/s at t = 0 s, a speed beyond 20000 m/s"),       # BD39
])
def test_an_end_load_far_outside_the_eos_is_refused_at_once(right, match):
    with pytest.raises(InputError, match=match):
        _sp(right)


def test_a_velocity_history_out_of_range_is_named_where_it_is():
    """BD22: 1e6 m/s for the first 50 ns failed in the Newton relaxation at step 1."""
    from femhotspot.transient.boundary import Velocity

    with pytest.raises(InputError, match=r"Velocity\(.*gave 1e\+06 m/s at t = 0 s"):
        _sp(Velocity(lambda t: 1e6 if t < 5e-8 else math.nan))
    with pytest.raises(InputError, match=r"gave nan at t = 4\.\d+e-08 s"):
        _sp(Velocity(lambda t: 0.0 if t < 5e-8 else math.nan))


# ------------------------------------------------------------------ heat capacity
@pytest.mark.parametrize("coef, match", [
    (dict(a0=0.5, a1=300.0, a2=1.8e5, a3=-419.4), r"Cv\(\S+ K\) = -"),            # TC05
    (dict(a0=0.0, a1=0.0, a2=0.0, a3=0.0), r"Cv\(1 K\) = inf"),                  # TC06
    (dict(a0=math.nan, a1=300.0, a2=1.8e5, a3=419.4), r"a0 = nan must be finite"),  # TC07
    (dict(a0="1", a1=300.0, a2=1.8e5, a3=419.4), r"a0 must be a number"),
])
def test_a_heat_capacity_is_checked_on_construction(coef, match):
    from femhotspot.grain.enthalpy import HeatCapacity

    with pytest.raises(InputError, match=match):
        HeatCapacity("bad", **coef)


def test_the_shipped_heat_capacity_passes_and_is_about_linear_below_a2_over_a3():
    """The docstring's claim (not T^3 at practical temperatures): Cv(400)/Cv(200) is
    near 2 (linear), far from 8 (T^3)."""
    from femhotspot.grain.enthalpy import HEAT_CAPACITIES

    hc = HEAT_CAPACITIES["hmx-eoslib"]
    assert 1.5 < float(hc(400.0) / hc(200.0)) < 2.0


def test_lindemann_refuses_a_non_positive_density_and_warns_past_its_turn():
    from femhotspot.grain.enthalpy import lindemann_tm

    for bad in (0.0, -1.0, math.nan):                                              # TC08/09
        with pytest.raises(InputError, match="rhos must be > 0"):
            lindemann_tm(520.0, bad, 1900.0, 2100.0)
    with pytest.warns(fh.ExtrapolationWarning, match="turns over"):               # TC10
        assert lindemann_tm(520.0, 1e5, 1900.0, 2100.0) < 520.0


# ------------------------------------------------------------------ sourced laws
def test_mcguire_tarver_explodes_at_constant_volume_as_eoslib_integrates_it():
    """issue 31 item 6: the shipped McGuire-Tarver set (LX-10) in a uniform, insulated
    sphere at 1000 K (no melting, Cv constant; the endothermic first step cools it to
    734 K before the second and third run away, at 37.9 us) against an independent integration of
    EOSlib's own equations (ThreeStepReactionTime.C: species lambda0..3, rates
    lambda_j k_j, dT/dt = sum Q_j rate_j / Cv; its constants in its units, kcal/mol
    with R = 1.987e-3 and cal/g with 4.1868 J): the time at which half the mass is final
    product agrees within 0.1 %."""
    from scipy.integrate import solve_ivp

    from femhotspot.grain.reaction import MCGUIRE_TARVER_Q, SequentialRate

    law = SequentialRate.mcguire_tarver()
    kin = fh.KINETICS["henson"].replace(Q=MCGUIRE_TARVER_Q)
    T0, Cv = 1000.0, fh.HMX.solid.Cv
    r = fh.hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=kin, nr=8,
                            t_end=1e-3, tol=1e-14, rate_law=law, criterion="local",
                            melting=False)
    R, cal = 1.987e-3, 4186.8
    Ta = [52.7 / R, 44.1 / R, 34.1 / R]
    lnZ = [48.7, 37.3, 28.1]
    Q = [-100.0 * cal, 300.0 * cal, 1200.0 * cal]

    def rhs(t, y):
        T, l1, l2, l3 = y
        k = [math.exp(z - ta / T) for z, ta in zip(lnZ, Ta)]
        r1, r2, r3 = (1 - l1 - l2 - l3) * k[0], l1 * k[1], l2 * k[2]
        return [(Q[0] * r1 + Q[1] * r2 + Q[2] * r3) / Cv, r1 - r2, r2 - r3, r3]

    def half(t, y):
        return y[3] - 0.5

    half.terminal = True
    ode = solve_ivp(rhs, (0.0, 1e-3), [T0, 0.0, 0.0, 0.0], method="Radau", rtol=1e-11,
                    atol=1e-14, events=half)
    exact = float(ode.t_events[0][0])
    assert r.ignited and abs(r.t_ignition / exact - 1.0) < 1e-3, (r.t_ignition, exact)
    assert law.heat == pytest.approx((-1 / 14, 3 / 14, 12 / 14), rel=1e-12)


def test_a_held_pressure_beyond_any_eos_warns():
    """RL23: 1e15 Pa, 2e4 x HMX's detonation pressure, ran without a word."""
    law = RX.ActivationVolumeRate(lnZ=29.35, Ta=17921.0, dV=1e-6)
    with pytest.warns(fh.ExtrapolationWarning, match="pressure = 1e\\+15 Pa is beyond"):
        ig(rate_law=law, pressure=1e15, t_end=1e-9)


class SeqByHand(RX.RateLaw):
    """A user's two-variable law that is SequentialRate's, method by method: every
    method the checked wrapper delegates."""

    n_progress = 2

    def __init__(self):
        self.seq = RX.SequentialRate((29.35, 28.0), (17921.0, 16000.0), (0.5, 0.5))

    def rate(self, T, lam):
        return self.seq.rate(T, lam)

    def derivative(self, T, lam):
        return self.seq.derivative(T, lam)

    def local_solve(self, a, h, T):
        return self.seq.local_solve(a, h, T)

    def released(self, lam):
        return self.seq.released(lam)

    def reacted(self, lam):
        return self.seq.reacted(lam)

    def heat_rate(self, T, lam):
        return self.seq.heat_rate(T, lam)

    def dlnk_dT(self, T, lam):
        return self.seq.dlnk_dT(T, lam)

    def step_ratio(self, *args):
        return self.seq.step_ratio(*args)


def test_a_users_multistep_law_through_the_checks_is_the_shipped_one_to_the_bit(
        monkeypatch):
    a = ig(rate_law=SeqByHand())
    # the shipped chain on the numpy path too (it would run compiled): the checks
    # around a user's law change no bit of what the same formulas give
    from femhotspot.grain import reaction

    monkeypatch.setattr(reaction, "_react_kernel", lambda *args: None)
    b = ig(rate_law=SeqByHand().seq)
    assert a.ignited and a.t_ignition == b.t_ignition
    assert np.array_equal(a.T, b.T)
