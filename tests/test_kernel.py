"""The compiled bulk step (numba) against the numpy step of the same scheme.

The two run the same operations in the same order on the same jitable formulas, so they
differ by round-off only: a last-bit difference in a logarithm or a power (numpy's and
LLVM's libm differ) or in the compiled step's fused multiply-adds and reciprocals (its
fast-math flags, ``_kernel.FAST``), amplified by the stiff solid at shocks and
reflections. How much a case amplifies round-off is a property of the case, so the tests
measure it: the numpy step is rerun with the piston speed changed in its last bit (a
relative 2e-16), and the two backends must differ by no more than 10 times that (plus
1e-12 of the field's range). Seen: the backends differ like the last-bit rerun, 1e-15 to
3e-9 of the range (the wall reflection amplifies most). The cells the disturbance has
not reached are held at rest exactly in the compiled step (the numpy step carries their
round-off pressures, ~1e-3 Pa), which is within the 1e-12 floor.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from femhotspot import HMX, InputError, MieGruneisenEOS, NumericalError
from femhotspot.transient import ramp, solve_piston, stop_at

numba = pytest.importorskip("numba")

from backends import agree, both  # noqa: E402


@pytest.mark.parametrize("kw", [
    dict(up=500.0, t_end=0.3e-6, length=1.0e-3),                          # default scheme
    dict(up=500.0, t_end=0.3e-6, length=1.0e-3, relaxation="euler", q_limiter=False),
    dict(up=1052.7, t_end=0.2e-6, length=0.8e-3),                         # solid shock
    dict(up=ramp(300.0, 0.1e-6, smooth=True), t_end=0.3e-6, length=1.0e-3, mut=1e-9),
    dict(up=stop_at(300.0, 0.1e-6), t_end=0.3e-6, length=1.0e-3, mut=1e-9),  # unloads
    # reflects (the wave meets the wall at ~0.19 us; by 0.5 us the doubly compressed
    # solid reaches TPa and the step collapses: 15243 steps against 2883 at 0.35 us)
    dict(up=500.0, t_end=0.35e-6, length=0.4e-3, right="wall"),
    dict(up=500.0, t_end=0.5e-6, length=0.4e-3, right="free"),            # releases
], ids=["trapezoid", "euler", "shock", "ramp", "stop", "wall", "free"])
def test_kernel_matches_numpy(kw):
    kw = dict(kw)
    up = kw.pop("up")
    a, b, c = both(up, **kw, snapshots=4)
    assert a.steps == b.steps
    for name in ("x", "u", "phi", "phit", "Ps", "T_bulk"):
        agree(a, b, c, name)
    assert a.energy_error < 1e-12 and b.energy_error < 1e-12


def test_kernel_matches_numpy_with_grains():
    a, b, c = both(500.0, t_end=0.3e-6, length=1.0e-3, snapshots=4, grain="fem", nr=20)
    assert a.info["grain_steps"] == b.info["grain_steps"]
    for name in ("T_peak_history", "T_grain_max", "T_bulk"):
        agree(a, b, c, name)
    assert b.info["grain_ledger_error"] < 1e-12


def test_cells_ahead_of_the_disturbance_stay_exactly_at_rest():
    # the disturbance moves at most one node per step: with fewer steps than cells
    # the far cells were never computed, and they hold the ambient state exactly
    r = solve_piston(500.0, t_end=0.05e-6, length=2.0e-3, snapshots=2, backend="numba")
    n = r.summary()["ncells"]
    assert r.steps < n
    assert r.info["cell_steps"] < n * r.steps
    far = slice(r.steps + 2, n)
    assert np.all(r.u[-1][far] == 0.0)
    assert np.all(r.phi[-1][far] == r.phi0)
    assert np.all(r.Ps[-1][far] == r.Ps[-1][-1])
    # a free surface feels the round-off pressure of the bed at rest: all cells run
    f = solve_piston(500.0, t_end=0.05e-6, length=2.0e-3, snapshots=2, backend="numba",
                     right="free")
    assert f.info["cell_steps"] == n * f.steps


def test_backend_choices_are_checked():
    with pytest.raises(InputError, match="backend"):
        solve_piston(500.0, t_end=1e-8, length=1e-3, backend="fortran")
    mg = HMX.replace(solid=MieGruneisenEOS(rhos0=1900.0, c0=2740.0, s=2.6, Gamma0=1.1,
                                           Cv=1500.0, Ts0=300.0))
    with pytest.raises(InputError, match="Hayes"):
        solve_piston(500.0, t_end=1e-8, length=1e-3, material=mg, backend="numba")
    # auto falls back to the numpy step for a solid the kernel does not take
    r = solve_piston(500.0, t_end=1e-8, length=1e-3, material=mg, snapshots=2)
    assert r.info["backend"] == "numpy"


@pytest.mark.parametrize("cfl", [3.0, 30.0])
def test_a_step_too_large_fails_alike_and_says_where(cfl, monkeypatch):
    # far above the CFL limit a step fails in its relaxation or inverts a cell; both
    # steps must fail the same way, with the time and step where it happened (cfl > 1
    # is refused as input; the bound is lifted here to reach the failure)
    from femhotspot.transient import lagrangian

    with pytest.raises(InputError, match="cfl"):
        solve_piston(1052.7, t_end=0.05e-6, length=0.4e-3, cfl=cfl)
    monkeypatch.setattr(lagrangian, "CFL_MAX", 100.0)
    msgs = []
    for backend in ("numpy", "numba"):
        with pytest.raises(NumericalError, match=r"at t = .* s, step \d+") as exc:
            solve_piston(1052.7, t_end=0.05e-6, length=0.4e-3, cfl=cfl, backend=backend)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1]


def test_without_numba_the_numpy_step_runs_and_numba_is_refused_clearly():
    code = (
        "from femhotspot import solve_piston, InputError\n"
        "from femhotspot._jit import HAVE_NUMBA\n"
        "assert not HAVE_NUMBA\n"
        "r = solve_piston(500.0, t_end=1e-8, length=1e-3, snapshots=2)\n"
        "assert r.info['backend'] == 'numpy'\n"
        "try:\n"
        "    solve_piston(500.0, t_end=1e-8, length=1e-3, backend='numba')\n"
        "except InputError as e:\n"
        "    assert 'pip install numba' in str(e), e\n"
        "else:\n"
        "    raise SystemExit('no error')\n"
        # the steady wave: Python right-hand side and numpy march, the same numbers
        "import femhotspot as fh\n"
        "w = fh.solve_wave(D=3500.0, grain='fem', nr=20)\n"
        "assert (w.info['bulk_backend'], w.info['grain_backend']) == ('numpy', 'numpy')\n"
        "print(repr(w.summary()['T_peak']), repr(w.summary()['zone_length']))\n")
    env = dict(os.environ, FEMHOTSPOT_NUMBA="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    import femhotspot as fh

    w = fh.solve_wave(D=3500.0, grain="fem", nr=20)
    assert (w.info["bulk_backend"], w.info["grain_backend"]) == ("numba", "numba")
    T_peak, zone = (float(v) for v in out.stdout.split())
    # numba integrates the bulk with the compiled BDF, numpy with SciPy's: the same
    # wave at the ODE tolerance (zone length: 1e-8, seen 4e-9) on steps that drift
    # apart by round-off, and the grain march, split per bulk step, moves with its
    # steps: T_peak to 1e-6 (seen 8e-8)
    assert abs(T_peak - w.summary()["T_peak"]) <= 1e-6 * T_peak
    assert abs(zone - w.summary()["zone_length"]) <= 1e-8 * zone


def test_results_do_not_depend_on_the_number_of_threads():
    from femhotspot._jit import numba_threads

    kw = dict(t_end=0.2e-6, length=1.0e-3, snapshots=3, grain="fem", nr=10,
              backend="numba")
    many = solve_piston(500.0, **kw)
    with numba_threads(1):
        assert numba.get_num_threads() == 1
        one = solve_piston(500.0, **kw)
    for name in ("x", "u", "phi", "phit", "Ps", "T_bulk", "T_peak_history"):
        assert np.array_equal(getattr(one, name), getattr(many, name)), name
    assert one.energy_error == many.energy_error


def _captured_bed(monkeypatch, at_step, **kw):
    """The compiled stepper's state before step ``at_step`` of a run, as copies."""
    from femhotspot.transient import steppers

    seen = {}
    real = steppers.JitStepper.step

    def spy(self, dt, pending, relax_after, u_piston, right_value):
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls == at_step:
            b = self.bed
            seen.update(st=self, dt1=pending + 0.5 * dt, mut=float(b.mut),
                        m=int(self.act[0]), cache=self.cache.copy(),
                        **{k: getattr(b, k).copy() for k in ("v", "e", "phi", "phit")})
        return real(self, dt, pending, relax_after, u_piston, right_value)

    monkeypatch.setattr(steppers.JitStepper, "step", spy)
    solve_piston(**kw, snapshots=2, backend="numba")
    return seen


@pytest.mark.parametrize("kw, at_step", [
    (dict(up=200.0, t_end=1.0e-6, length=2.5e-3), 600),     # plateau + bed ahead
    (dict(up=1052.7, t_end=0.2e-6, length=0.8e-3), 300),    # solid shock at the head
    (dict(up=60.0, t_end=1.0e-6, length=1.0e-3, mut=1e-9), 400),   # two waves
], ids=["200", "shock", "60"])
def test_the_relaxations_early_exit_is_the_full_newton_to_round_off(monkeypatch, kw,
                                                                    at_step):
    # _relax_cell(taylor=True) stops after an update below TAYLOR_DPHI that crosses no
    # switch and carries the thermodynamics to the new phi to first order.  Its phi
    # must be the full iteration's to 2 ulp (the update it skips is ~1e-21; the two
    # paths' last bits differ), and its (rhos, Ps, T, dPc/drhos) those of the state
    # it returns, evaluated afresh, to round-off: the first-order error is ~N^2 d^2 <
    # 1e-18.  The round-off floor of a fresh evaluation: x = rhos/rhos0 carries an ulp
    # (fast-math's reciprocal), which the power x^(N-1) makes (N-1) ulp, i.e. akto
    # x^N eps absolute in Pc (and Ps) and (N-1) eps relative in dPc/drhos.  Allowed:
    # 2 eps (rhos), 4 akto x^N eps (Ps), 8 eps (T), 2 N eps (dPc/drhos).  Seen: 0,
    # 1.7, 2.6 and 10 eps (dPc/drhos: 2 N = 19.6).  (A first-order term left out shows at once:
    # the wrong dec/drhos put T off by 6e5 eps.)
    import math

    from femhotspot.transient import _kernel as K

    s = _captured_bed(monkeypatch, at_step, **kw)
    st, m = s["st"], s["m"]
    rhos0, akto, N = st.eos[0], st.eos[1], st.eos[2]
    eps = np.finfo(float).eps
    E = math.exp(-s["dt1"] / s["mut"])
    early = 0
    for i in range(m):
        v, e = s["v"][i], s["e"][i]
        args = (st.eos, st.cmp, s["dt1"], s["mut"], E, True, v, e, s["phi"][i],
                s["phit"][i], *s["cache"][:, i])
        a = K._relax_cell(*args, True)
        b = K._relax_cell(*args, False)
        assert a[2] and b[2]
        assert abs(a[0] - b[0]) <= 2.0 * np.spacing(b[0]), i
        assert a[1] == b[1] or abs(a[1] - b[1]) <= 2.0 * np.spacing(b[1]), i
        if a[7] == 0.0:               # the early exit (it returns no Pc, ec, es)
            early += 1
            rhos, Ps, T, dpc = K._thermo(st.eos, st.cmp, v, e, a[0], a[1])
            assert abs(a[3] - rhos) <= 2.0 * eps * rhos, i
            assert abs(a[4] - Ps) <= 4.0 * eps * akto * (rhos / rhos0) ** N, (i, a[4], Ps)
            assert abs(a[5] - T) <= 8.0 * eps * T, (i, a[5], T)
            assert abs(a[6] - dpc) <= 2.0 * N * eps * dpc, (i, a[6], dpc)
    assert early >= 10, (early, m)      # the test exercised the early exit


def test_thread_tuner_keeps_the_faster_thread_count(monkeypatch):
    """On a busy machine one thread can be 10-40x faster than two (TRIALS.md); the
    tuner measures both and keeps the faster, and leaves numba's count as it was."""
    import time

    numba = pytest.importorskip("numba")
    from femhotspot import _jit
    from femhotspot._jit import ThreadTuner

    if numba.get_num_threads() < 2:
        pytest.skip("one thread only")
    assert ThreadTuner().plan == [1] * ThreadTuner.WARM      # a short run: one thread
    monkeypatch.setattr(_jit, "_cores_busy", lambda n: False)   # this test's own clock
    tuner = ThreadTuner(probe=4, period=10, warm=0)
    clock = [0.0]
    monkeypatch.setattr(time, "perf_counter", lambda: clock[0])
    chosen = []
    for _ in range(28):
        n = tuner.start()
        assert numba.get_num_threads() == n
        clock[0] += 0.01 if n == 1 else 1.0        # one thread is the faster here
        tuner.stop()
        chosen.append(n)
        assert numba.get_num_threads() == tuner.most
    # the probe, one thread first; the all-thread call stalls (100x): the probe ends
    assert chosen[:5] == [1] * 4 + [tuner.most]
    assert chosen[5:15] == [1] * 10 and tuner.history[0] == 1


def test_thread_tuner_bounds_what_its_probes_cost(monkeypatch):
    """issue 32 item 5: on a busy machine the probes themselves left a run 1.6-2.5x
    slower than one thread.  One thread is probed first, a stalled all-thread call
    (STALL x the one-thread mean) ends the probe at once and a merely slower probe
    after EARLY calls; where all threads win, they run the period; where the load
    average shows every core busy, there is no probe."""
    import time

    numba = pytest.importorskip("numba")
    from femhotspot import _jit
    from femhotspot._jit import ThreadTuner

    if numba.get_num_threads() < 2:
        pytest.skip("one thread only")
    busy_cores = [False]
    monkeypatch.setattr(_jit, "_cores_busy", lambda n: busy_cores[0])
    clock = [0.0]
    monkeypatch.setattr(time, "perf_counter", lambda: clock[0])

    def run(tuner, calls, cost):
        chosen = []
        for _ in range(calls):
            n = tuner.start()
            clock[0] += cost(n)
            tuner.stop()
            chosen.append(n)
        return chosen

    stalled = ThreadTuner(probe=16, period=10, warm=0)
    chosen = run(stalled, 2 * (16 + 1 + 10), lambda n: 0.01 if n == 1 else 0.5)
    assert [k for k, n in enumerate(chosen) if n != 1] == [16, 43]  # one call a probe
    assert stalled.history == [1, 1]
    slower = ThreadTuner(probe=16, period=10, warm=0)
    chosen = run(slower, 2 * (16 + 4 + 10), lambda n: 0.01 if n == 1 else 0.015)
    assert [k for k, n in enumerate(chosen) if n != 1] == [16, 17, 18, 19, 46, 47, 48, 49]
    busy_cores[0] = True
    loaded = ThreadTuner(probe=4, period=10, warm=0)
    assert set(run(loaded, 40, lambda n: 0.01)) == {1} and loaded.history == [1] * 4
    busy_cores[0] = False
    idle = ThreadTuner(probe=4, period=10, warm=0)
    chosen = run(idle, 4 + 4 + 10 + 4 + 4 + 10, lambda n: 0.02 if n == 1 else 0.01)
    assert chosen[8:18] == [idle.most] * 10 and chosen[26:36] == [idle.most] * 10
    assert idle.history == [idle.most, idle.most]
