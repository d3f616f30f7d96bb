"""Grain model: conservation, manufactured-solution orders, deposition, Stefan problem."""

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.optimize import brentq
from scipy.special import erf

from femhotspot.grain import Enthalpy, FiniteDifference, FiniteElement, build, load_mesh
from femhotspot.grain.base import Banded
from femhotspot.grain.fd import conserved_weights
from femhotspot.grain.fem import make_mesh

LAW = Enthalpy(Ts0=300.0, Cv=1500.0, Tm=520.0, qm=0.22e6, melting=True)
LINEAR = Enthalpy(Ts0=300.0, Cv=1500.0, Tm=520.0, qm=0.22e6, melting=False)
MESHES = ["uniform", "graded"]


def models(nr=40):
    return [FiniteElement(make_mesh(kind, nr), el) for el in ("P1", "P2") for kind in MESHES]


# ------------------------------------------------------------------ enthalpy law
def test_enthalpy_law_round_trip_and_plateau():
    u = np.linspace(-50, 600, 2001)
    T = LAW.temperature(u)
    lam = LAW.liquid_fraction(u)
    plateau = (lam > 0) & (lam < 1)
    assert np.all(T[plateau] == LAW.Tm)
    assert np.all(T[lam == 0] <= LAW.Tm) and np.all(T[lam == 1] >= LAW.Tm)
    assert np.allclose(LAW.enthalpy(T, lam), u)
    assert np.all(np.diff(T) >= 0)
    d, off = LAW.linearization(LAW.piece(u))
    assert np.allclose(d * u + off, T - LAW.Ts0)
    assert np.allclose(LINEAR.temperature(u), 300 + u)


# ---------------------------------------------------------------- conservation
@pytest.mark.parametrize("model", models(), ids=lambda m: m.name)
def test_pure_conduction_conserves_energy_to_round_off(model):
    rng = np.random.default_rng(1)
    # a field across all three pieces (solid, plateau, liquid), with melting on
    u = 100.0 + 400.0 * rng.random(model.s.size)
    e0 = model.energy(u)
    for dtau in (1e-4, 1e-3, 1e-2, 0.1):
        for scheme in ("trbdf2", "euler"):
            u, _ = model.step(u, dtau, LAW, scheme)
    # Each stage conserves exactly up to the backward error of its banded LU solve,
    # eps ||c K|| ||u|| ~ 1e-14 per stage for these steps (c ||K|| <= ~1e3): 1e-12 over 8.
    assert abs(model.energy(u) - e0) <= 1e-12 * abs(e0)
    # and it relaxes to the uniform state of the same energy
    u, _ = model.step(u, 50.0, LAW, "euler")
    assert np.ptp(LAW.temperature(u)) < 1e-6


def test_fd_conserves_its_own_weights_not_the_sphere_integral():
    fd = FiniteDifference(40)
    c = conserved_weights(40)
    assert np.max(np.abs(c @ fd.K.dense())) < 1e-10 * np.abs(fd.K.dense()).max()
    rng = np.random.default_rng(2)
    u = 100.0 + 400.0 * rng.random(fd.s.size)
    cu0, e0 = c @ u, fd.energy(u)
    for _ in range(20):
        u, _ = fd.step(u, 1e-3, LAW)
    assert abs(c @ u - cu0) <= 1e-13 * cu0
    assert abs(fd.energy(u) - e0) > 1e-6 * e0   # measured as an integral it drifts


# ------------------------------------------------------------------ deposition
@pytest.mark.parametrize("model", models(25) + [FiniteDifference(25)], ids=lambda m: m.name)
def test_deposit_is_exact_including_cut_element(model):
    for s_h in (0.013, 0.0676, 0.2, 0.5, 0.999, 1.0):
        du = model.deposit_profile(s_h)
        assert abs(3 * model.weights @ du - 1.0) < 1e-13
    if isinstance(model, FiniteElement):
        du = model.deposit_profile(0.3)
        assert np.all(du[model.s > 0.3 + 2 / 25] == 0.0)           # local: no tail


def test_fe_weights_are_the_sphere_volume():
    for m in models(17):
        assert math.isclose(m.weights.sum(), 1 / 3, rel_tol=1e-14)
    fd = FiniteDifference(17)
    assert np.allclose(fd.weights, FiniteElement(make_mesh("uniform", 17), "P1").weights,
                       rtol=1e-13)


# ------------------------------------------------------ manufactured solutions
def exact(s, tau):
    return np.exp(-tau) * np.cos(np.pi * s) + 1.0


def source(s):
    s = np.asarray(s, float)
    sinc = np.where(s > 0, np.sin(np.pi * s) / np.where(s > 0, s, 1.0), np.pi)
    return (np.pi ** 2 - 1.0) * np.cos(np.pi * s) + 2 * np.pi * sinc


def mms_error(model, tau_end=0.05, nsteps=1000):
    """u_t = lap u + q with u = e^-tau cos(pi s) + 1 (adiabatic at both ends)."""
    q = model.project(source)
    u = model.interpolate(lambda s: exact(s, 0.0))
    dt = tau_end / nsteps
    for k in range(nsteps):
        amp = math.exp(-(k + 0.5) * dt)   # Strang: half source, conduction, half source
        u = u + 0.5 * dt * amp * q
        u, _ = model.step(u, dt, LINEAR, "trbdf2")
        u = u + 0.5 * dt * amp * q
    return model.l2_error(u, lambda s: exact(s, tau_end))


@pytest.mark.parametrize("kind,order,ns", [
    ("P1", 2, (8, 16, 32, 64)), ("FD", 2, (8, 16, 32, 64)), ("P2", 3, (4, 8, 16, 32))])
def test_manufactured_solution_orders(kind, order, ns):
    def make(n):
        return FiniteDifference(n) if kind == "FD" else FiniteElement(make_mesh("uniform", n), kind)

    errs = np.array([mms_error(make(n)) for n in ns])
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert abs(slope - order) < 0.1, (errs, slope)
    # the time error is negligible: doubling the steps does not change the finest error
    assert abs(mms_error(make(ns[-1]), nsteps=2000) / errs[-1] - 1) < 0.02


# ------------------------------------------------------------- Stefan problem
class DirichletSlab(FiniteElement):
    """Slab with the temperature held at node 0 (row replaced), for the Stefan test."""

    def __init__(self, n, element, u_wall):
        super().__init__(np.linspace(0.0, 1.0, n + 1), element, geometry="slab")
        M, K = self.M.dense(), self.K.dense()
        M[0, :] = 0.0
        M[0, 0] = 1.0
        K[0, :] = 0.0
        self.M, self.K = Banded(M, self.p), Banded(K, self.p)
        self.u_wall = u_wall


def neumann_solution(stefan):
    lam = brentq(lambda x: x * math.exp(x * x) * math.erf(x) - stefan / math.sqrt(math.pi),
                 1e-6, 5.0)
    return lam


@pytest.mark.parametrize("element", ["P1", "P2"])
def test_one_phase_stefan_against_neumann(element):
    # Solid initially at Tm fills x > 0; the wall x = 0 is held at Tm + dT from t0 on;
    # alpha = 1 in these units. Front X = 2 lam sqrt(t) with
    # lam exp(lam^2) erf(lam) = St / sqrt(pi), St = Cv dT / qm.
    dT = 0.5 * LAW.latent
    lam = neumann_solution(dT / LAW.latent)
    t0, t1 = (0.1 / (2 * lam)) ** 2, (0.5 / (2 * lam)) ** 2

    def T_exact(x, t):
        X = 2 * lam * math.sqrt(t)
        return np.where(x < X, LAW.Tm + dT * (1 - erf(x / (2 * np.sqrt(t))) / math.erf(lam)),
                        LAW.Tm)

    def u_of(x, t):
        X = 2 * lam * math.sqrt(t)
        return np.where(x < X, T_exact(x, t) - LAW.Ts0 + LAW.latent, LAW.theta_melt)

    errs, fronts = [], []
    for n in (25, 50, 100, 200):
        m = DirichletSlab(n, element, u_wall=float(u_of(0.0, t0)))
        u = u_of(m.s, t0)
        nsteps = 400
        dt = (t1 - t0) / nsteps
        for _ in range(nsteps):
            # M and K have the wall row replaced, so every stage keeps u_0 = u_wall
            u, _ = m.step(u, dt, LAW, "trbdf2")
        assert math.isclose(u[0], m.u_wall, rel_tol=1e-13)
        lamf = LAW.liquid_fraction(u)
        front = float(trapezoid(lamf, m.s))   # liquid depth
        fronts.append(abs(front - 0.5))
        errs.append(m.l2_error(LAW.temperature(u), lambda x: T_exact(x, t1)))
    errs = np.array(errs)
    # The nodal enthalpy method is first order at a sharp isothermal front (the kink
    # of T across the front is not resolved by any polynomial degree).
    assert np.all(np.diff(errs) < 0)
    slope = -np.polyfit(np.log([25, 50, 100, 200]), np.log(errs), 1)[0]
    assert slope > 0.85
    assert fronts[-1] < 1e-3          # front within a fifth of a cell of Neumann's


# --------------------------------------------------------------------- meshes
def test_shipped_meshes_load(tmp_path):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "meshes"
    for name in ("sphere_uniform_100.msh", "sphere_graded_100.msh"):
        v = load_mesh(root / name)
        assert v[0] == 0.0 and v[-1] == 1.0 and v.size == 101
        m = build("fem", 100, "P1", str(root / name))
        assert math.isclose(m.weights.sum(), 1 / 3, rel_tol=1e-13)
    assert np.allclose(load_mesh(root / "sphere_uniform_100.msh"), make_mesh("uniform", 100))


@pytest.mark.parametrize("kw,match", [
    ({"model": "xyz", "nr": 10}, "model"),
    ({"model": "fem", "nr": 10, "element": "P3"}, "element"),
    ({"model": "fd", "nr": 10, "mesh": "graded"}, "uniform grid"),
    ({"model": "fem", "nr": 10, "mesh": "/no/such/mesh.msh"}, "no such file"),
    ({"model": "fd", "nr": 1}, "nr"),
])
def test_bad_grain_input(kw, match):
    with pytest.raises(ValueError, match=match):
        build(**kw)


# ------------------------------------------------- monotone deposit, batches, memory
@pytest.mark.parametrize("model", models(40) + [FiniteDifference(40)], ids=lambda m: m.name)
def test_deposit_is_monotone_and_exact_for_every_radius(model):
    s_h = np.geomspace(1e-3, 1.0, 300)
    du = model.deposit_profile(s_h)
    assert du.shape == (s_h.size, model.s.size)
    assert np.all(du >= 0.0)                                     # nothing is cooled
    assert np.max(np.abs(3 * du @ model.weights - 1.0)) < 1e-13  # exact energy
    if isinstance(model, FiniteElement) and model.p == 1:
        # lumped P1: each increment is a local average of the density 1/s_h^3
        assert np.max(du * s_h[:, None] ** 3) <= 1.0 + 1e-12
    for k in (0, 150, 299):                                      # batch == singles
        assert np.allclose(du[k], model.deposit_profile(float(s_h[k])), rtol=1e-14, atol=0)


def test_consistent_projection_overshoots_and_cools():
    # What the lumped deposit fixes (issue 9): the Galerkin projection M^-1 b of a small
    # hot spot overshoots the density and delivers part of the energy as cooling.
    m = FiniteElement(make_mesh("uniform", 100), "P1")
    c = m.deposit_profile(0.05, "consistent")
    assert abs(3 * m.weights @ c - 1.0) < 1e-13
    assert c.max() * 0.05 ** 3 > 1.1
    assert -3 * (np.minimum(c, 0.0) @ m.weights) > 0.05


@pytest.mark.parametrize("model", [FiniteElement(make_mesh("graded", 30), "P1"),
                                   FiniteElement(make_mesh("uniform", 30), "P2"),
                                   FiniteDifference(30)], ids=lambda m: m.name)
@pytest.mark.parametrize("scheme", ["trbdf2", "euler"])
def test_a_batch_of_spheres_equals_single_runs(model, scheme):
    rng = np.random.default_rng(7)
    nb = 6
    # hot spots of different sizes and strengths, straddling the melting plateau
    s_h = np.linspace(0.05, 0.6, nb)
    u = 150.0 + (120.0 + 60.0 * rng.random(nb))[:, None] * model.deposit_profile(s_h) * s_h[
        :, None] ** 3
    dtau = np.geomspace(1e-4, 3e-2, nb)
    batch = u.copy()
    singles = [u[i].copy() for i in range(nb)]
    for _ in range(15):
        batch, _ = model.step(batch, dtau, LAW, scheme)
        singles = [model.step(singles[i], dtau[i], LAW, scheme)[0] for i in range(nb)]
    assert np.any((LAW.liquid_fraction(batch) > 0) & (LAW.liquid_fraction(batch) < 1))
    err = np.max(np.abs(batch - np.array(singles)))
    assert err <= 1e-12 * np.max(np.abs(batch)), err
    assert np.allclose(model.energy(batch), model.energy(u), rtol=1e-12) or isinstance(
        model, FiniteDifference)


def test_banded_end_to_end_memory_is_linear_in_nr():
    import tracemalloc

    tracemalloc.start()
    m = FiniteElement(make_mesh("uniform", 20000), "P1")
    u = np.full(m.s.size, 100.0) + m.deposit_profile(0.01) * 1e-4
    u, _ = m.step(u, 1e-4, LAW)
    fd = FiniteDifference(20000)
    fd.step(np.full(fd.s.size, 100.0), 1e-4, LAW)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # a dense 20001^2 matrix would be 3.2 GB (and was: Banded densified); banded
    # storage and the sparse assembly need O(n): measured 13 MB here
    assert peak < 60e6, peak / 1e6


def test_shipped_meshes_are_installed_and_found_from_any_folder(tmp_path, monkeypatch):
    from femhotspot.grain.fem import shipped_meshes

    assert {"sphere_graded_100.msh", "sphere_uniform_100.msh"} <= set(shipped_meshes())
    monkeypatch.chdir(tmp_path)   # no meshes/ folder here
    for name in ("sphere_graded_100.msh", "sphere_graded_100", "meshes/sphere_graded_100.msh"):
        v = make_mesh(name, 0)
        assert v.size == 101 and v[0] == 0.0 and v[-1] == 1.0
        assert np.allclose(v, make_mesh("graded", 100, 2.0), atol=1e-12)
    with pytest.raises(ValueError, match="shipped one"):
        make_mesh("nonexistent.msh", 0)


def test_wheel_carries_the_meshes(tmp_path):
    import subprocess
    import sys
    import zipfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                        "-w", str(tmp_path), str(root)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    wheel = next(tmp_path.glob("femhotspot-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "femhotspot/meshes/sphere_graded_100.msh" in names
    assert "femhotspot/data/table_2_1.csv" in names
    assert "femhotspot/eos/mie_gruneisen.py" in names
