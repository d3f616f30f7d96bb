"""The compiled gas step (numba, femhotspot.transient._gaskernel) against the numpy step.

The same measure as tests/test_kernel.py: the two run the same operations in the same
order on the same jitable formulas, so they differ by round-off, amplified by the case;
the numpy step is rerun with the piston speed changed in its last bit (2e-16 relative),
and the backends must differ by no more than 10 times that, plus 1e-12 of the field's
range. The gas-free, reaction-free limit of the compiled gas step (a vacuum in the
pores) is held to the compiled gas-free step the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from femhotspot import InputError, NumericalError
from femhotspot.eos.products import JWLProducts, StiffenedGas
from femhotspot.transient import ramp, solve_piston, stop_at
from femhotspot.transient.gas import AIR, GasPhase, SurfaceBurn

numba = pytest.importorskip("numba")

from backends import agree, both  # noqa: E402

AIR_STP = GasPhase(AIR, density=1.177, pressure=101325.0)
FIELDS = ("x", "u", "phi", "phit", "Ps", "P", "Pg", "T_bulk")


@pytest.mark.parametrize("kw", [
    dict(up=500.0, t_end=0.2e-6, length=1.0e-3, ncells=200, gas=AIR_STP),
    dict(up=1053.0, t_end=0.08e-6, length=0.6e-3, ncells=200, relaxation="euler",
         gas=AIR_STP),
    dict(up=500.0, t_end=0.2e-6, length=1.0e-3, ncells=200,
         gas=GasPhase(StiffenedGas(gamma=2.0, P_inf=1e8, q=1e5), density=10.0,
                      pressure=1e7)),
    dict(up=500.0, t_end=0.3e-6, length=0.4e-3, ncells=100, right="wall", gas=AIR_STP),
    dict(up=stop_at(200.0, 0.1e-6), t_end=0.4e-6, length=1.0e-3, ncells=150,
         right="free", tension=1e6, gas=AIR_STP),
], ids=["air", "shock", "stiffened", "wall", "free"])
def test_gas_kernel_matches_numpy(kw):
    kw = dict(kw)
    up = kw.pop("up")
    a, b, c = both(up, **kw, snapshots=4)
    assert a.steps == b.steps
    for name in FIELDS:
        agree(a, b, c, name)
    assert a.energy_error < 1e-12 and b.energy_error < 1e-12
    if "tension" in kw:
        assert np.any(b.phi[-1] < b.phit[-1])     # the grains parted: separation ran


BURNING = dict(t_end=0.12e-6, length=1.5e-3, ncells=225, grain="fem", nr=10,
               kinetics="henson", gas=GasPhase(burn=SurfaceBurn(rate=100.0, pressure=1e9,
                                                                 n=1.0)))


def _captured(monkeypatch, at_step):
    """The numpy stepper of a burning run before its step ``at_step``: a copy of its
    bed, its piston, its right end and the step's arguments."""
    import copy

    from femhotspot.transient import steppers

    seen = {}
    real = steppers.NumpyStepper.step

    def spy(self, *args):
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls == at_step:
            seen.update(bed=copy.deepcopy(self.bed), piston=self.piston.copy(),
                        right=self.right, args=args)
        return real(self, *args)

    monkeypatch.setattr(steppers.NumpyStepper, "step", spy)
    solve_piston(ramp(1000.0, 20e-9, smooth=True), **BURNING, snapshots=2, backend="numpy")
    return seen


def test_the_gas_kernels_steps_are_the_numpy_steps_while_the_bed_burns(monkeypatch):
    # A whole burning run amplifies round-off without bound where a hot spot runs away
    # (its Arrhenius rate), and the backends' last bits enter in every cell and step, a
    # last-bit rerun's in one place: a run's fields are no measure there.  So the steps
    # themselves are compared: from one state of a burning bed (products in the pores,
    # cells burnt out, the surface burn around the relaxations), ten steps of each
    # stepper, which must agree to 1e-12 of each field's range.  Seen, one step from
    # every 100th state of the run: 1e-19-1e-16 (x, u, eg), up to 1.6e-13 in the
    # solid's energy e and the bulk temperature, in the cells whose last solid is
    # burning (the gas's work per unit of the solid's mass is Y / (1 - Y) times the
    # mixture's).
    import copy

    from femhotspot.transient.steppers import GasJitStepper, NumpyStepper

    seen = _captured(monkeypatch, 2000)
    bed0 = seen["bed"]
    assert np.any(bed0.Y == 1.0) and np.any(bed0.ignited & (bed0.Y < 1.0))
    out = []
    for kind in (NumpyStepper, GasJitStepper):
        bed = copy.deepcopy(bed0)
        st = kind(bed, True, "trapezoid", seen["right"], 0.4, True)
        st.piston[:] = seen["piston"]

        def surface(tau, bed=bed):
            bed.burn(tau, None, bed.ignited)

        st.burn = surface
        dt, pending, relax_after, up, rv = seen["args"]
        rows = []
        for _ in range(10):
            st.cfl_dt()
            work, dEc, rb, Tb = st.step(dt, pending, relax_after, up, rv)
            pending = 0.5 * dt
            rows.append((work, dEc, rb, Tb))
        out.append((bed, st, rows))
    (a, sa, ra), (b, sb, rb_) = out
    for name in ("x", "u", "v", "e", "eg", "phi", "phit", "Y", "burnt"):
        A, B = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(A - B)) <= 1e-12 * np.max(np.abs(A)), name
    for (wa, da, rba, Ta), (wb, db, rbb, Tb) in zip(ra, rb_):
        assert abs(wa - wb) <= 1e-12 * abs(wa)
        for A, B in ((da, db), (rba, rbb), (Ta, Tb)):
            assert np.nanmax(np.abs(A - B)) <= 1e-12 * np.nanmax(np.abs(A))
    assert abs(sa.energy - sb.energy) <= 1e-13 * abs(sa.energy)


def test_a_burning_run_ignites_alike_on_both_backends():
    # the hot spots' ignitions (where and when) on the two backends.  The steps agree to
    # round-off (above), which the run amplifies where hot spots run away: to 0.12 us
    # the latest ignitions differ by 8e-8 of the run's time (a last-bit rerun of the
    # numpy step: 2e-9), the first by 1e-24 s; a missing or misplaced exchange would
    # move them by nanoseconds.  Run to 0.08 us, past the first burn-outs
    kw = dict(BURNING, snapshots=4, t_end=0.08e-6)
    a = solve_piston(ramp(1000.0, 20e-9, smooth=True), **kw, backend="numpy")
    b = solve_piston(ramp(1000.0, 20e-9, smooth=True), **kw, backend="numba")
    assert a.steps == b.steps
    assert np.nanmax(b.burnt[-1]) == 1.0      # some cells burnt out
    on = np.isfinite(a.t_ignition)
    assert on.sum() > 20 and np.array_equal(on, np.isfinite(b.t_ignition))
    assert np.max(np.abs(a.t_ignition[on] - b.t_ignition[on])) <= 1e-6 * a.t[-1]


def test_vacuum_on_the_gas_kernel_is_the_gas_free_kernel():
    # the gas-free, reaction-free limit on the compiled path: a vacuum in the pores runs
    # the gas kernel, whose every formula reduces to the gas-free one
    kw = dict(t_end=0.2e-6, length=1.0e-3, ncells=150, snapshots=4, grain="fd", nr=20)
    a = solve_piston(500.0, **kw, backend="numba")
    b = solve_piston(500.0, **kw, backend="numba", gas=GasPhase())
    c = solve_piston(lambda t: 500.0 * (1.0 + 2.0 ** -52), **kw, backend="numpy")
    d = solve_piston(500.0, **kw, backend="numpy")
    assert a.steps == b.steps
    assert np.all(b.Pg == 0.0) and np.all(b.Y == 0.0)
    for name in ("x", "u", "phi", "phit", "Ps", "T_bulk", "T_peak_history"):
        A, B, C, D = (np.asarray(getattr(r, name)) for r in (a, b, c, d))
        scale = float(np.max(np.abs(A)))
        ulp = float(np.max(np.abs(D - C)))
        assert float(np.max(np.abs(A - B))) <= 10.0 * ulp + 1e-12 * scale, name


def test_gas_kernel_keeps_the_cells_ahead_of_the_disturbance_exactly_at_rest():
    # the disturbance moves one node per step at most: with fewer steps than cells the
    # far cells are never computed and hold the bed at rest exactly (air at 1 bar)
    r = solve_piston(500.0, t_end=0.05e-6, length=2.0e-3, ncells=400, snapshots=2,
                     backend="numba", gas=AIR_STP)
    n = 400
    assert r.steps < n and r.info["cell_steps"] < n * r.steps
    far = slice(r.steps + 2, n)
    assert np.all(r.u[-1][far] == 0.0)
    assert np.all(r.phi[-1][far] == r.phi[0][far])
    assert np.all(r.Pg[-1][far] == r.Pg[0][far]) and np.all(r.Ps[-1][far] == r.Ps[0][far])
    # the numpy step carries the round-off of the bed's balance at rest there
    a = solve_piston(500.0, t_end=0.05e-6, length=2.0e-3, ncells=400, snapshots=2,
                     backend="numpy", gas=AIR_STP)
    assert np.max(np.abs(a.P[-1][far] - r.P[-1][far])) < 1e-2
    # a free end moves from the start: every cell is computed in every step
    f = solve_piston(500.0, t_end=0.05e-6, length=2.0e-3, ncells=400, snapshots=2,
                     backend="numba", gas=AIR_STP, right="free")
    assert f.info["cell_steps"] == n * f.steps


def test_gas_kernel_results_do_not_depend_on_the_number_of_threads():
    from femhotspot._jit import numba_threads

    kw = dict(t_end=0.15e-6, length=1.0e-3, ncells=150, snapshots=3, gas=AIR_STP,
              backend="numba")
    many = solve_piston(500.0, **kw)
    with numba_threads(1):
        one = solve_piston(500.0, **kw)
    for name in FIELDS:
        assert np.array_equal(getattr(one, name), getattr(many, name)), name


def test_gas_backend_choices_are_checked():
    @dataclass(frozen=True)
    class MyJWL(JWLProducts):
        """A fluid of one's own: the compiled step does not know its formulas."""

    mine = GasPhase(MyJWL(A=858.0805e9, B=7.546531e9, R1=4.306, R2=0.80, omega=0.3,
                          rho_ref=1901.2, E_det=5786.0e3))
    with pytest.raises(InputError, match="JWLProducts or StiffenedGas"):
        solve_piston(300.0, 1e-8, length=1e-4, ncells=10, backend="numba", gas=mine)
    r = solve_piston(300.0, 1e-8, length=1e-4, ncells=10, snapshots=2, gas=mine)
    assert r.info["backend"] == "numpy"
    r = solve_piston(300.0, 1e-8, length=1e-4, ncells=10, snapshots=2, gas=AIR_STP)
    assert r.info["backend"] == "numba"


def test_a_gas_step_too_large_fails_alike_and_says_where(monkeypatch):
    from femhotspot.transient import lagrangian

    monkeypatch.setattr(lagrangian, "CFL_MAX", 100.0)
    msgs = []
    for backend in ("numpy", "numba"):
        with pytest.raises(NumericalError, match=r"at t = .* s, step \d+") as exc:
            solve_piston(1052.7, t_end=0.05e-6, length=0.4e-3, cfl=30.0, backend=backend,
                         gas=AIR_STP)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1]


def test_blas_stays_on_one_thread_while_the_compiled_kernels_run(monkeypatch):
    """numpy's long dot products run on OpenBLAS's threads, whose spinning kept the
    compiled kernels' threads waiting (a 100 mm gas run on 16,600 cells: 25 ms a step,
    3.9 ms with BLAS on one thread; femhotspot._jit.one_blas_thread): a compiled piston
    run keeps BLAS on one thread, the numpy path leaves it alone, and the limit is
    lifted after the run."""
    from threadpoolctl import threadpool_info

    import femhotspot.transient.controller as ctl

    if numba.get_num_threads() < 2:
        pytest.skip("numba runs on one thread here: nothing is limited")

    def blas():
        return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]

    before = blas()
    seen = []
    run = ctl.Controller.run

    def watched(self, *a, **k):
        seen.append(blas())
        return run(self, *a, **k)

    monkeypatch.setattr(ctl.Controller, "run", watched)
    for backend in ("numba", "numpy"):
        solve_piston(500.0, t_end=0.02e-6, length=0.2e-3, ncells=40, backend=backend,
                     gas=AIR_STP)
    assert seen[0] and all(n == 1 for n in seen[0]), seen
    assert seen[1] == before and blas() == before


def test_the_gas_kernels_take_the_tuners_thread_count(monkeypatch):
    """The compiled gas step's parallel passes run on the thread count its ThreadTuner
    chooses (femhotspot._jit): where every core is already busy, one thread, for every
    pass of every step (the threads would wait for a descheduled one: a piston fit's
    runs beside a second test worker took 3x longer); on an idle machine the tuner
    probes all threads too."""
    import femhotspot._jit as jit
    from femhotspot.transient import _gaskernel

    most = numba.get_num_threads()
    if most < 2:
        pytest.skip("numba runs on one thread here: there is nothing to choose")
    seen = []
    for name in ("hydro", "relax", "start"):
        kernel = getattr(_gaskernel, name)

        def watched(*a, _k=kernel):
            seen.append(numba.get_num_threads())
            return _k(*a)

        monkeypatch.setattr(_gaskernel, name, watched)
    monkeypatch.setattr(jit.ThreadTuner, "WARM", 0)
    kw = dict(t_end=0.05e-6, length=0.3e-3, ncells=60, backend="numba", gas=AIR_STP)
    monkeypatch.setattr(jit, "_cores_busy", lambda n: True)
    solve_piston(500.0, **kw)
    # the bed's first state and first CFL bound come before the tuner's first decision
    assert len(seen) > 50 and set(seen[2:]) == {1}, sorted(set(seen[2:]))
    seen.clear()
    monkeypatch.setattr(jit, "_cores_busy", lambda n: False)
    solve_piston(500.0, **kw)
    assert {1, most} <= set(seen)
    assert numba.get_num_threads() == most
