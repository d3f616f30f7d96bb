"""Chapter 2: reduction of quasi-static records and the constitutive fits."""

import json
import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import HMX
from femhotspot import compaction as cmp
from femhotspot import quasistatic as qs
from femhotspot.cli import main

C = HMX.compaction


def synthetic(sigma0=4.2e6, kappa=0.027, noise=0.03, n=80, seed=3):
    rng = np.random.default_rng(seed)
    phi = np.linspace(0.70, 0.95, n)
    pe = (1 - C.cf) * (phi - C.fp)
    beta = sigma0 * phi * cmp.h(pe, kappa) * np.exp(noise * rng.standard_normal(n))
    return phi, beta


@pytest.mark.parametrize("sigma0,kappa", [(6.0e6, 0.03), (2.3e6, 0.028), (9e6, 0.04)])
def test_fit_recovers_sigma0_and_kappa(sigma0, kappa):
    phi, beta = synthetic(sigma0, kappa)
    f = qs.fit_intergranular_stress(phi, beta, fp=C.fp, cf=C.cf)
    # within 4 standard errors (the errors come from the fit itself), and close
    assert abs(f.sigma0 - sigma0) < 4 * f.stderr_sigma0 and abs(f.sigma0 / sigma0 - 1) < 0.03
    assert abs(f.kappa - kappa) < 4 * f.stderr_kappa and abs(f.kappa / kappa - 1) < 0.01
    assert 0.02 < f.rms_log < 0.04          # the 3 % noise put in


def test_fit_without_noise_is_exact():
    phi, beta = synthetic(noise=0.0)
    f = qs.fit_intergranular_stress(phi, beta)
    assert math.isclose(f.sigma0, 4.2e6, rel_tol=1e-8)
    assert math.isclose(f.kappa, 0.027, rel_tol=1e-8)


def test_reduce_loads_inverts_the_definitions():
    phi, beta = synthetic(noise=0.0, n=50)
    mass, bore, rhos = 2.0e-3, 0.015, 1903.0
    area = math.pi * bore ** 2 / 4
    height = mass / (rhos * area * phi)
    total = 2 * area * phi * beta
    fa, ft = total / 1.6, 0.6 * total / 1.6     # 60 % of the applied load transmitted
    red = qs.reduce_loads(fa, ft, height, mass, bore, rhos, smooth=False)
    assert np.allclose(red.phi, phi, rtol=1e-13) and np.allclose(red.beta, beta, rtol=1e-12)
    assert np.allclose(red.tmd, 100 * phi)
    sm = qs.smooth3([0.0, 3.0, 0.0, 3.0])
    assert np.allclose(sm, [0.0, 1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="mass"):
        qs.reduce_loads(fa, ft, height, -1.0, bore)
    with pytest.raises(ValueError, match="phi"):
        qs.reduce_loads(fa, ft, height / 2, mass, bore)


def test_fit_no_load():
    rng = np.random.default_rng(5)
    phi = np.linspace(0.66, 0.95, 40)
    phit = C.fp + C.cf * (phi - C.fp) + 1e-4 * rng.standard_normal(phi.size)
    nl = qs.fit_no_load(phi, phit)
    assert abs(nl.cf - C.cf) < 2e-3 and abs(nl.fp - C.fp) < 5e-3 and nl.rms < 2e-4


def test_table_2_1():
    t = qs.table_2_1()
    assert len(t["sample"]) == 27
    samples = {s[:5]: v for s, v in zip(t["sample"], t["speed"])}    # "HMX 1" -> speed
    for speed in (10, 150, 300):
        assert sum(v == speed for v in samples.values()) == 3   # three samples each
    i = list(t["sample"]).index("HMX 8D")
    assert t["initial_tmd"][i] == 89.6 and t["peak_tmd"][i] == 97.1
    assert t["max_stress"][i] == 113.5
    assert np.all(t["peak_tmd"] > t["initial_tmd"])


def test_fit_goes_straight_into_the_wave_model():
    phi, beta = synthetic(sigma0=6e6, kappa=0.03, noise=0.01)
    f = qs.fit_intergranular_stress(phi, beta)
    w = fh.solve_wave(D=1000.0, material=f.material(HMX))
    ref = fh.solve_wave(D=1000.0)
    assert abs(w.up / ref.up - 1) < 0.02


def test_cli_fit_quasistatic(tmp_path, capsys):
    phi, beta = synthetic()
    phit = C.fp + C.cf * (phi - C.fp)
    data = tmp_path / "data.csv"
    rows = ["phi,beta [Pa],phit"] + [f"{a},{b},{c}" for a, b, c in zip(phi, beta, phit)]
    data.write_text("\n".join(rows) + "\n")
    out = tmp_path / "fit"
    assert main(["fit-quasistatic", str(data), "--out", str(out), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert abs(fit["kappa"] / 0.027 - 1) < 0.01
    for name in ("fit.json", "compaction.toml", "reduced.csv", "fit.png"):
        assert (out / name).stat().st_size > 0
    cfg = fh.load_config(out / "compaction.toml")
    assert math.isclose(cfg.compaction.kap, fit["kappa"]) and cfg.compaction.muc == C.muc
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n")
    assert main(["fit-quasistatic", str(bad), "--out", str(tmp_path / "b")]) == 2
