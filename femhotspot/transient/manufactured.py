"""A manufactured solution of the piston solver's two-phase system, for its observed order.

The method of manufactured solutions (Roache 2002; Salari and Knupp 2000): choose smooth
fields, put them into the equations, and add what is left over to the scheme as source
terms; the scheme must then converge to the chosen fields at its design order.  The
fields here cover every term of the bed's equations in Lagrangian mass coordinate m
(``docs/gas_phase.md``, 1.1 and 1.4):

    dx/dt = u,   v = dx/dm
    du/dt = -dP/dm + S_u,                   P = phi Ps + (1 - phi) Pg
    de/dt = -(phi Ps dv/dt + Pg v g) / (1 - Y) + S_e
    deg/dt = -((1 - phi) Pg dv/dt - Pg v g) / Y + S_eg
    dphi/dt = g + S_phi,                    g = phi (1 - phi) (Ps - Pg - beta) / muc
    dphit/dt = (f(phi) - phit) / mut + S_phit,   f(phi) = fp + cf (phi - fp)

with Ps = Ps(rhos, e - B(phi - phit)), rhos = (1 - Y) / (phi v), Pg = Pg(Y / ((1 - phi)
v), eg), beta = sigma0 h(phi - phit) rhos phi / rhos0: the gas's and the solid's
shares of the work, the compaction's work on the gas and its dissipation, the yield
relaxation.  Without a gas (``gas`` None) Y = 0, Pg = 0 and there is no eg.  With a
surface burn (``burn_rate``) the gas's mass fraction grows, dY/dt = (1 - Y0) db/dt,
the burnt mass takes its energy e to the gas and the solid keeps its density and its
elastic fraction, which adds (e - eg) (dY/dt) / Y to deg/dt and -phi (dY/dt) / (1 - Y)
to dphi/dt and to dphit/dt.

The chosen fields, of xi = m / M in [0, 1] and t, are a piston face x(0, t) = D(t)
moving into the bed against a wall x(M, t) = L with a standing wave on top,

    x = L xi + D(t) (1 - xi) + L eps(t) sin(pi xi),

rhos, es, the yield overshoot f(phi) - phit and eg as smooth waves about a compressed,
warm, yielding state, and phi from rhos and v.  They stay where every branch of the
scheme is one branch (the cell compressed and yielding: f(phi) > phit, 0 < phi - phit
< kap, Ps > 0 so the face stays in contact and no cell separates), with no artificial
viscosity (q_quad = q_lin = 0) since the fields are smooth.  The sources are evaluated
from the fields by 4th-order central differences (h = 1e-3 of the unit in xi and of the
period in t: their errors, ~1e-12 relative, are far below the scheme's), with the
material's own EOS functions but not the bed's evaluations, so the bed's algebra (the
shares of the work, the rate, the exchange) is checked as well as the scheme's order.

What it does not cover: the artificial viscosity and the tension cut-off (inactive in
a smooth compression), a burn rate that depends on the pressure (the burnt fraction
is then no closed form; tests/test_gas.py checks the burn's own step for its order),
the hot spots' reacted mass, the grains, and the compiled stepper (which runs the same
formulas; tests/test_kernel.py holds the two together).

What it found: the first version burnt after the whole step (a Lie split of the burn
from the rest), and the burning case (50 m/s) converged at first order (observed
0.8-1.0 between 400 and 800 cells); at 400 cells its errors were 6 (x) to 275 (eg)
times those of the symmetric split that replaced it (:class:`.NumpyStepper`'s
``burn``), which is second order.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import check_phi0, check_positive
from ..eos.products import HMX_JWL, FluidEOS
from ..errors import InputError
from ..material import compaction as cmp
from ..material.params import HMX, Material
from .bed import Bed
from .boundary import Wall
from .gas import GasPhase, SurfaceBurn
from .steppers import NumpyStepper, Sources

__all__ = ["Manufactured", "observed_orders"]

#: The fields whose errors :meth:`Manufactured.errors` reports: on the nodes (x, u) and
#: in the cells.
FIELDS = ("x", "u", "phi", "phit", "e", "eg")


def _d(f, z, h):
    """df/dz by the 4th-order central difference of step h."""
    return (f(z - 2 * h) - 8.0 * f(z - h) + 8.0 * f(z + h) - f(z + 2 * h)) / (12.0 * h)


class Manufactured:
    """A manufactured solution of the bed (module docstring) and the runs that verify it.

    Parameters
    ----------
    gas : FluidEOS or None
        The pore gas's EOS (default the products, ``HMX_JWL``); None: the gas-free bed.
    Y : float
        The gas's mass fraction [-] (ignored without gas); 0.01 puts some 100 kg/m3 of
        products in the pores at a pressure near the solid's.
    material : Material
        The bed's material (its solid EOS and compaction law).
    length : float
        The bed's length L [m].
    phi0 : float
        The solid fraction about which the fields vary [-].
    period : float
        The fields' period [s] (their frequency omega = 2 pi / period).
    t_end : float
        The time at which the errors are measured [s].
    mut : float
        The yield relaxation time [s].
    viscosity : tuple of float
        The artificial viscosity's (q_quad, q_lin) [-]: none by default (the fields
        are smooth); the solver's (1.0, 0.3) to see that its limited viscosity keeps
        the order where the flow is smooth.
    burn_rate : float
        With a gas, a surface burn of this regression rate [m/s], independent of the
        pressure (n = 0), in every cell from t = 0 (0: none, Y constant).  The burnt
        fraction is then b = 1 - (1 - r t / R0)^3, which the burn's step integrates
        exactly, and Y = Y0 + (1 - Y0) b; the burn's terms enter the equations of
        eg, phi and phit (module docstring).
    """

    def __init__(self, gas: FluidEOS | None = HMX_JWL, Y: float = 0.01,
                 material: Material = HMX, length: float = 0.5e-3, phi0: float = 0.85,
                 period: float = 100e-9, t_end: float = 40e-9, mut: float = 5e-9,
                 viscosity: tuple[float, float] = (0.0, 0.0), burn_rate: float = 0.0):
        if gas is not None and not isinstance(gas, FluidEOS):
            raise InputError(f"Manufactured: gas = {gas!r} must be a FluidEOS "
                             "(femhotspot.eos.products: HMX_JWL, AIR, StiffenedGas(...)) "
                             "or None for the gas-free bed")
        if not isinstance(material, Material):
            raise InputError(f"Manufactured: material = {material!r} must be a Material")
        if gas is not None and not (isinstance(Y, (int, float)) and 0.0 < Y < 0.5):
            raise InputError(f"Manufactured: Y = {Y!r} must be a gas mass fraction in "
                             "(0, 0.5) [-] (0.01 by default); for no gas give gas=None")
        check_phi0(phi0, material)
        for name, value, unit in (("length", length, "m"), ("period", period, "s"),
                                  ("t_end", t_end, "s"), ("mut", mut, "s")):
            check_positive(f"Manufactured: {name}", value, unit)
        q = tuple(viscosity)
        if len(q) != 2 or not all(isinstance(x, (int, float)) and 0.0 <= x < math.inf
                                  for x in q):
            raise InputError(f"Manufactured: viscosity = {viscosity!r} must be two "
                             "numbers >= 0, (q_quad, q_lin) [-]")
        if burn_rate and gas is None:
            raise InputError(f"Manufactured: burn_rate = {burn_rate!r} m/s burns into a "
                             "gas; give gas (e.g. HMX_JWL) or burn_rate = 0")
        if not (isinstance(burn_rate, (int, float)) and burn_rate >= 0.0
                and burn_rate * t_end < material.grain.R0):
            raise InputError(f"Manufactured: burn_rate = {burn_rate!r} must be a rate "
                             f">= 0 [m/s] below R0 / t_end = "
                             f"{material.grain.R0 / t_end:.4g} m/s (the grains burn out "
                             "before t_end above it)")
        self.gas, self.Y, self.material, self.length = gas, Y, material, length
        self.phi0, self.period, self.t_end, self.mut = phi0, period, t_end, mut
        self.viscosity, self.burn_rate = q, burn_rate
        self._check_fields()

    def _check_fields(self) -> None:
        """The fields stay where the scheme has one branch (module docstring), at every
        time up to t_end, or an InputError says which condition fails."""
        c = self.material.compaction
        xi = np.linspace(0.0, 1.0, 201)
        for t in np.linspace(0.0, self.t_end, 41):
            with np.errstate(invalid="ignore", divide="ignore"):
                st = self.state(xi, t)
            pe = st["phi"] - st["phit"]
            bad = [what for what, ok in (
                ("0 < phi < 1", np.all((st["phi"] > 0.0) & (st["phi"] < 1.0))),
                (f"0 < phi - phit < kap = {c.kap:g}", np.all((pe > 0.0) & (pe < c.kap))),
                ("Ps > 0", np.all(st["Ps"] > 0.0)),
                ("Pg finite", np.all(np.isfinite(st["Pg"]))))
                if not ok]
            if bad:
                raise InputError(f"Manufactured: with phi0 = {self.phi0:g} the fields "
                                 f"leave the scheme's single branch at t = {t:.3g} s "
                                 f"({', '.join(bad)} fails); keep phi0 near 0.85, the "
                                 "default")

    def gas_fraction(self, t: float) -> float:
        """Y(t) [-]: Y0 + (1 - Y0) b(t) with the burn, Y without, 0 without a gas."""
        if self.gas is None:
            return 0.0
        if self.burn_rate == 0.0:
            return self.Y
        b = 1.0 - (1.0 - self.burn_rate * t / self.material.grain.R0) ** 3
        return self.Y + (1.0 - self.Y) * b

    @property
    def mass(self) -> float:
        """The bed's mass per unit area M [kg/m2]."""
        return self.phi0 * self.material.solid.rhos0 / (1.0 - self.gas_fraction(0.0)) * self.length

    def _w(self) -> float:
        return 2.0 * math.pi / self.period

    def position(self, xi, t, order: int = 0):
        """x(xi, t) [m], or its first (``order`` 1) or second time derivative."""
        L, w = self.length, self._w()
        aD, aE, th = 0.004, 0.003, 0.3
        D = (aD * L * (1.0 - math.cos(w * t)), aD * L * w * math.sin(w * t),
             aD * L * w * w * math.cos(w * t))[order]
        E = (aE * math.sin(w * t + th), aE * w * math.cos(w * t + th),
             -aE * w * w * math.sin(w * t + th))[order]
        return (L * xi if order == 0 else 0.0) + D * (1.0 - xi) + L * E * np.sin(np.pi * xi)

    def volume(self, xi, t):
        """v = dx/dm [m3/kg] (exact)."""
        L, w = self.length, self._w()
        D = 0.004 * L * (1.0 - math.cos(w * t))
        E = 0.003 * math.sin(w * t + 0.3)
        return (L - D + np.pi * L * E * np.cos(np.pi * xi)) / self.mass

    def state(self, xi, t):
        """The cell fields at (xi, t): a dict of v, phi, phit, e, eg, and the derived
        rhos, Ps, Pg, P, beta, g (the compaction rate) and the yield rate [SI]."""
        s, c, w = self.material.solid, self.material.compaction, self._w()
        Y = self.gas_fraction(t)
        v = self.volume(xi, t)
        rhos = s.rhos0 * (1.004 + 0.002 * np.cos(np.pi * xi) * math.cos(w * t))
        phi = (1.0 - Y) / (v * rhos)
        over = 0.004 + 0.001 * np.sin(2.0 * np.pi * xi - w * t)     # f(phi) - phit
        phit = c.fp + c.cf * (phi - c.fp) - over
        pe = phi - phit
        es = 2.0e4 * (1.0 + 0.3 * np.sin(np.pi * xi + w * t))
        e = es + cmp.B(pe, c, s.rhos0)
        Ps = s.pressure_from_energy(rhos, es)
        beta = c.sigma0 * cmp.h(pe, c.kap) * rhos * phi / s.rhos0
        if self.gas is None:
            eg = Pg = np.zeros_like(phi)
        else:
            eg = 1.0e6 * (1.0 + 0.1 * np.cos(np.pi * xi - w * t))
            Pg = self.gas.pressure(Y / ((1.0 - phi) * v), eg)
        g = phi * (1.0 - phi) * (Ps - Pg - beta) / c.muc
        return dict(v=v, phi=phi, phit=phit, e=e, eg=eg, rhos=rhos, Ps=Ps, Pg=Pg,
                    P=phi * Ps + (1.0 - phi) * Pg, beta=beta, g=g, yield_rate=over / self.mut)

    def sources(self, xi_nodes, xi_cells, t) -> Sources:
        """The source terms at time t [s] on the nodes and cells at xi_nodes, xi_cells."""
        Y, M = self.gas_fraction(t), self.mass
        ht, hx = 1e-3 * self.period, 1e-3
        st = self.state(xi_cells, t)
        # the burn: dY of the solid's mass goes to the gas with its energy e, the
        # solid's density and elastic fraction kept (so phi and phit fall alike)
        Yt = _d(self.gas_fraction, t, ht) if self.burn_rate else 0.0
        burn_phi = st["phi"] * Yt / (1.0 - Y)

        def rate(key):
            return _d(lambda tt: self.state(xi_cells, tt)[key], t, ht)

        vt = _d(lambda tt: self.volume(xi_cells, tt), t, ht)
        phi, Ps, Pg, v, g = st["phi"], st["Ps"], st["Pg"], st["v"], st["g"]
        Su = (self.position(xi_nodes, t, 2)
              + _d(lambda z: self.state(z, t)["P"], xi_nodes, hx) / M)
        Se = rate("e") + (phi * Ps * vt + Pg * v * g) / (1.0 - Y)
        Seg = None
        if self.gas is not None:
            Seg = (rate("eg") + ((1.0 - phi) * Pg * vt - Pg * v * g) / Y
                   - (st["e"] - st["eg"]) * Yt / Y)
        return Sources(Su, Se, Seg, rate("phi") - g + burn_phi,
                       rate("phit") - st["yield_rate"] + burn_phi)

    def run(self, ncells: int, steps_per_cell: float = 1.0) -> dict:
        """Run the scheme with the sources on ``ncells`` cells, with a fixed step
        t_end / (steps_per_cell ncells); returns the fields' largest errors at t_end
        (``FIELDS``, each over its largest deviation from the field's mean, [-]) and
        the steps' largest CFL number ``cfl`` [-]."""
        if not (isinstance(ncells, (int, np.integer)) and ncells >= 4):
            raise InputError(f"Manufactured.run: ncells = {ncells!r} must be an integer "
                             ">= 4")
        check_positive("Manufactured.run: steps_per_cell", steps_per_cell, "-",
                       "1 (the default) is a CFL number of 0.23")
        n = int(ncells)
        gas = burn = None
        if self.burn_rate:
            burn = SurfaceBurn(self.burn_rate, 1e9, 0.0)
        if self.gas is not None:
            gas = GasPhase(self.gas, density=100.0, pressure=1e7, burn=burn)
        bed = Bed(self.material, self.phi0, n, self.length, self.mut, *self.viscosity, gas=gas)
        xi_n = np.linspace(0.0, 1.0, n + 1)
        xi_c = 0.5 * (xi_n[1:] + xi_n[:-1])
        bed.dm = np.full(n, self.mass / n)
        bed.mnode = np.concatenate(([0.5], np.ones(n - 1), [0.5])) * (self.mass / n)
        st = self.state(xi_c, 0.0)
        bed.x = self.position(xi_n, 0.0)
        bed.u = self.position(xi_n, 0.0, 1)
        bed.v = np.diff(bed.x) / bed.dm
        bed.e, bed.phi, bed.phit = st["e"].copy(), st["phi"].copy(), st["phit"].copy()
        if gas is not None:
            bed.Y, bed.Y0, bed.eg = np.full(n, self.Y), self.Y, st["eg"].copy()
        stepper = NumpyStepper(bed, True, "trapezoid", Wall(), 1.0, False)
        stepper.source = lambda t: self.sources(xi_n, xi_c, t)
        stepper.piston[:] = 0.0, bed.u[0]
        if burn is not None:
            # as the piston solver's controller has it: around the relaxations
            everyone = np.ones(n, bool)
            stepper.burn = lambda tau: bed.burn(tau, None, everyone)
        steps = max(1, round(steps_per_cell * n))
        dt = self.t_end / steps
        cfl = 0.0
        for k in range(steps):
            cfl = max(cfl, dt / stepper.cfl_dt())
            last = k == steps - 1
            stepper.step(dt, 0.0 if k == 0 else 0.5 * dt, last,
                         float(self.position(0.0, (k + 1) * dt, 1)), 0.0)

        ex = self.state(xi_c, self.t_end)
        ex["x"], ex["u"] = (self.position(xi_n, self.t_end, k) for k in (0, 1))
        out = {"cfl": cfl}
        for key in FIELDS:
            if key == "eg" and gas is None:
                continue
            ref = ex[key]
            out[key] = float(np.max(np.abs(getattr(bed, key) - ref))
                             / np.max(np.abs(ref - ref.mean())))
        return out


def observed_orders(errors: list[dict]) -> dict:
    """The observed orders log2(e_k / e_k+1) of each field between grids that halve the
    cell, from :meth:`Manufactured.run`'s results on them (coarse first)."""
    keys = [k for k in errors[0] if k != "cfl"]
    return {k: [math.log2(a[k] / b[k]) for a, b in zip(errors, errors[1:])] for k in keys}
