"""Old module paths (before the steady/, material/, studies/ layout) stay importable."""

from __future__ import annotations

import importlib
import pickle
import subprocess
import sys

import pytest

from femhotspot._compat import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_path_is_the_new_module(old):
    new = importlib.import_module("femhotspot." + MOVED[old])
    assert importlib.import_module("femhotspot." + old) is new


def test_old_from_imports_and_private_names():
    from femhotspot.bulk import integrate_bulk
    from femhotspot.steady import bulk
    from femhotspot.sweep import _config_key  # noqa: F401 (private names come along)

    assert integrate_bulk is bulk.integrate_bulk


def test_monkeypatch_through_the_old_name(monkeypatch):
    import femhotspot.kinetics as old
    import femhotspot.material.kinetics as new

    monkeypatch.setattr(old, "_probe_attribute", 1, raising=False)
    assert new._probe_attribute == 1


def test_pickle_with_old_class_path_loads():
    """A pickle written before the move names femhotspot.params.Material."""
    import femhotspot as fh

    # protocol 0 names classes as newline-terminated text, so the rename is exact
    blob = pickle.dumps(fh.HMX, protocol=0)
    blob = blob.replace(b"femhotspot.material.params", b"femhotspot.params")
    assert b"femhotspot.params" in blob
    assert pickle.loads(blob) == fh.HMX


def test_old_path_in_a_fresh_interpreter():
    """Without importing femhotspot first: the parent's import installs the finder."""
    code = ("import femhotspot.threshold as t, femhotspot.studies.threshold as n; "
            "assert t is n; print('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_api_functions_keep_their_names_after_old_imports():
    """fh.solve and fh.hugoniot are functions; importing their old module paths (as a
    pickle or an old script may) must not rebind them to the modules."""
    code = ("import femhotspot as fh, femhotspot.solve, femhotspot.hugoniot; "
            "from femhotspot.solve import solve_wave; "
            "import femhotspot.bulk; femhotspot.bulk.integrate_bulk; "
            "assert callable(fh.solve) and callable(fh.hugoniot); "
            "assert fh.solve.__module__ == 'femhotspot.steady.solve'; print('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


# --- the grain's enthalpy H / Cv was ``u`` (the bulk's velocity is u): it is theta now


def _law():
    from femhotspot.grain import Enthalpy

    return Enthalpy(Ts0=300.0, Cv=1500.0, Tm=520.0, qm=2.2e5)


@pytest.mark.parametrize("method", ["temperature", "excess", "slope", "piece",
                                    "liquid_fraction", "H"])
def test_old_keyword_u_warns_and_gives_the_same(method):
    import numpy as np

    law = _law()
    theta = np.array([-20.0, 100.0, 220.0, 300.0, 366.7, 500.0])
    new = getattr(law, method)(theta=theta)
    with pytest.warns(DeprecationWarning, match=rf"{method}\(u=\.\.\.\).*'theta'"):
        old = getattr(law, method)(u=theta)
    np.testing.assert_array_equal(old, new)
    with pytest.raises(TypeError, match="both 'u'"):
        getattr(law, method)(u=theta, theta=theta)


def test_old_keyword_on_the_radial_models_and_react():
    import numpy as np

    from femhotspot.grain import build
    from femhotspot.grain.reaction import Reaction, react
    from femhotspot.material import kinetics

    law = _law()
    for name in ("fem", "fd"):
        m = build(name, 12)
        theta = 50.0 * (1.0 - m.s ** 2) + 10.0
        with pytest.warns(DeprecationWarning):
            assert m.energy(u=theta) == m.energy(theta)
        with pytest.warns(DeprecationWarning):
            a, _ = m.step(u=theta, dtau=0.01, law=law)
        b, _ = m.step(theta, 0.01, law)
        np.testing.assert_array_equal(a, b)
        with pytest.warns(DeprecationWarning):
            assert m.l2_error(u=theta, exact=lambda s: 0 * s) == m.l2_error(theta, lambda s: 0 * s)
    m = build("fem", 12).lumped()
    rx = Reaction.from_kinetics(kinetics.KINETICS["rogers"], 1500.0)
    theta = np.full(m.s.size, 900.0)
    with pytest.warns(DeprecationWarning):
        a = react(m, u=theta, lam=np.zeros_like(theta), dtau=1e-3, t_per_tau=1e-6,
                  law=law, rx=rx)
    b = react(m, theta, np.zeros_like(theta), 1e-3, 1e-6, law, rx)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_old_attribute_names_warn():
    import femhotspot as fh
    from femhotspot.transient.hotspots import CellHotspots

    law = _law()
    with pytest.warns(DeprecationWarning, match="theta_melt"):
        assert law.u_melt == law.theta_melt == 220.0
    cells = CellHotspots(3, fh.Material(), nr=8)
    with pytest.warns(DeprecationWarning, match="'theta'"):
        assert cells.u is cells.theta
