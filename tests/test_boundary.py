"""The right end of the piston solver's bed as objects (femhotspot.transient.boundary).

All at 0.5 m/s into 5 mm (the elastic regime: the steady viscoelastic wave at D = 493.4
m/s), as the acoustic-limit tests of test_transient.py; 400 cells, ~1 s each compiled."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.errors import InputError
from femhotspot.transient import solve_piston
from femhotspot.transient.boundary import (
    Boundary,
    Free,
    Impedance,
    Traction,
    Velocity,
    Wall,
    resolve_boundary,
)

L, UP = 5e-3, 0.5
D = fh.end_state(up=UP).D
RHO0 = 0.81 * fh.HMX.solid.rhos0


def _run(right, t_end=1.8 * L / D, up=UP, **kw):
    kw = {"length": L, "ncells": 400, "snapshots": 10, "omega_speed": 484.5, **kw}
    return solve_piston(up, t_end, right=right, **kw)


def _roundoff(right, name, **kw):
    """How far a run's field moves when the piston speed changes in its last bit
    (relative 2e-16): the round-off this case amplifies (as tests/test_kernel.py)."""
    a = _run(right, **kw)
    c = _run(right, up=UP * (1.0 + 2.0 ** -52), **kw)
    return a, float(np.max(np.abs(getattr(a, name) - getattr(c, name))))


def test_a_prescribed_velocity_end_is_the_mirror_image_of_the_piston():
    """Velocity(-up) on the right pushes as the piston does on the left: the solid
    pressure is its own mirror image at every snapshot, through the two waves' meeting
    and beyond, to the round-off the case amplifies (the two ends' positions round
    differently; seen 3e-9 of the range, 0.8x the last-bit rerun), and the work
    through the right end equals the piston's (seen 2e-12)."""
    r, ulp = _roundoff(Velocity(-UP), "Ps")
    for k in range(1, len(r.t)):
        asym = float(np.max(np.abs(r.Ps[k] - r.Ps[k][::-1])))
        assert asym <= 10.0 * ulp + 1e-12 * float(np.max(np.abs(r.Ps))), (k, asym, ulp)
    assert math.isclose(r.info["work_right"], r.info["work"], rel_tol=1e-9)
    assert r.energy_error < 1e-12
    assert r.info["right"] == "velocity"


def test_a_traction_end_holds_its_pressure_history():
    """Traction(p(t)), a ramp to the incident wave's stress rho0 D up over a tenth of
    the window: the last cell's stress follows p (cell-centred, so within 1 % of p0
    where the ramp is over, seen 0.34 %), whatever arrives from the piston; the ledger
    closes with the work the pressure does."""
    p0, tau = RHO0 * D * UP, 0.18 * L / D
    r = _run(Traction(lambda t: p0 * min(t / tau, 1.0)), snapshots=19)
    P = r.phi * r.Ps
    after = r.t >= 2 * tau
    assert np.all(np.abs(P[after, -1] / p0 - 1) < 0.01), P[after, -1] / p0
    assert r.info["work_right"] < 0.0      # the bed pushes the outside back on average
    assert r.energy_error < 1e-12


def test_an_impedance_end_matched_to_the_wave_absorbs_it():
    """Impedance(rho0 D), the steady wave's impedance: the wave leaves through the end.
    The end's stress stays at the incident one (a wall doubles it; seen 0.99) and
    nothing comes back: mid-bed keeps the incident stress after the front has left
    (seen 0.98; at a wall 1.97).  5 % off in Z reflects ~2.5 %: 1.015 / 0.965 seen."""
    r = _run(Impedance(RHO0 * D))
    P = r.phi * r.Ps
    k = int(np.argmin(np.abs(r.t - 0.8 * L / D)))
    P_inc = P[k][100]
    assert abs(P[-1][-1] / P_inc - 1) < 0.03
    assert abs(P[-1][200] / P_inc - 1) < 0.03
    w = _run("wall")
    Pw = w.phi * w.Ps
    assert Pw[-1][200] / Pw[k][100] > 1.9
    assert r.info["work_right"] < 0.0 and r.energy_error < 1e-12


class Spring(Boundary):
    """A user's boundary: a linear spring behind the end, p = k (x - x0)."""

    name = "spring"

    def __init__(self, k, x0):
        self.k, self.x0 = k, x0

    def value(self, t, dt, x, u):
        return self.k * (x - self.x0)


@pytest.mark.parametrize("right", [Spring(1e13, L), Impedance(RHO0 * D, 1e5),
                                   Velocity(lambda t: -0.3 * UP * min(t / 2e-6, 1.0))],
                         ids=["spring", "impedance", "velocity"])
def test_every_boundary_runs_alike_on_both_backends(right):
    """A boundary of one's own, and the shipped kinds: the compiled and numpy steps
    agree to the round-off the case amplifies (10x the numpy step's last-bit rerun, as
    tests/test_kernel.py) and both close the energy ledger with the end's work."""
    kw = dict(t_end=4e-6, ncells=200, snapshots=4)
    a = _run(right, backend="numpy", **kw)
    b = _run(right, backend="numba", **kw)
    c = _run(right, backend="numpy", up=UP * (1.0 + 2.0 ** -52), **kw)
    assert a.steps == b.steps
    for name in ("x", "u", "phi", "Ps"):
        A, B, C = (getattr(r, name) for r in (a, b, c))
        diff, ulp = float(np.max(np.abs(A - B))), float(np.max(np.abs(A - C)))
        assert diff <= 10.0 * ulp + 1e-12 * float(np.max(np.abs(A))), (name, diff, ulp)
    assert math.isclose(a.info["work_right"], b.info["work_right"], rel_tol=1e-6)
    assert a.energy_error < 1e-12 and b.energy_error < 1e-12


def test_the_shortcuts_are_the_objects():
    w = _run(Wall(), t_end=1.2 * L / D, snapshots=3)
    s = _run("wall", t_end=1.2 * L / D, snapshots=3)
    assert np.array_equal(w.Ps, s.Ps) and w.info["right"] == "wall"
    assert isinstance(resolve_boundary("free"), Free)
    assert resolve_boundary("open").name == "open" and resolve_boundary("wall").closed


@pytest.mark.parametrize("make, match", [
    (lambda: resolve_boundary("absorbing"), r"right = 'absorbing' is not a boundary; use "
                                           r"'open', 'wall', 'free', 'traction:P'"),
    (lambda: resolve_boundary(3.0), r"right = 3.0; use 'open', 'wall', 'free', a text "
                                    r"form .* or a boundary object"),
    (lambda: Traction("high"), r"Traction: the pressure must be a number \[Pa\]"),
    (lambda: Velocity(lambda t: 1 / 0), r"Velocity: the speed function failed at t = 0"),
    (lambda: Impedance(-1.0), r"Impedance: Z = -1.0 must be > 0 \[Pa s/m\]"),
])
def test_bad_boundaries_are_refused_clearly(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_a_user_boundary_that_fails_mid_run_says_when():
    class Bad(Boundary):
        def value(self, t, dt, x, u):
            return float("nan") if t > 1e-7 else 0.0

    with pytest.raises(InputError, match=r"the right boundary Bad\(\) gave nan at t = "
                                         r".*must be a finite number \[Pa\]"):
        _run(Bad(), t_end=3e-7)


def test_a_configuration_names_its_boundary_by_text():
    """piston.right = "impedance:Z" (TOML, --set, the CLI's --right) runs the same bed
    as Impedance(Z), to the bit, and a config.toml that holds it reruns it."""
    from femhotspot.config import apply_overrides, load_config
    from femhotspot.transient import solve_piston_config

    Z = round(RHO0 * D, 3)
    cfg = apply_overrides(load_config(None), [
        f"wave.up={UP!r}", "piston.t_end=2e-6", f"piston.length={L!r}", "piston.ncells=400",
        "piston.snapshots=3", "wave.omega_speed=484.5", f"piston.right=impedance:{Z!r}"])
    a = solve_piston_config(cfg)
    b = _run(Impedance(Z), t_end=2e-6, snapshots=3)
    assert np.array_equal(a.Ps, b.Ps) and a.info["right"] == "impedance"
    for text, kind in (("traction:1e5", Traction), ("velocity:-0.1", Velocity),
                       ("free", Free), ("wall", Wall)):
        assert isinstance(resolve_boundary(text), kind)
