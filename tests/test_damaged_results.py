"""Damaged result files are refused on load, naming the array or scalar (issue 31 item
5; TRIALS RF04-RF14, XF03, XF04), instead of loading and crashing later."""

import json

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.cli import main
from femhotspot.errors import InputError
from femhotspot.transient import PistonResult


@pytest.fixture(scope="module")
def piston_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("p") / "p.npz"
    fh.solve_piston(200.0, 2e-7, snapshots=5).save(p)
    return p


@pytest.fixture(scope="module")
def wave_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("w") / "w.npz"
    fh.solve_wave(up=300.0, grain="fem", nr=10).save(p)
    return p


def _edit(src, dst, arrays=None, meta=None):
    with np.load(src) as z:
        members = {k: z[k] for k in z.files}
    m = json.loads(str(members.pop("__meta__")))
    for k, f in (arrays or {}).items():
        members[k] = f(members[k])
    m.update(meta or {})
    np.savez(dst, __meta__=np.array(json.dumps(m)), **members)
    return dst


@pytest.mark.parametrize("arrays, meta, match", [
    ({"phi": lambda a: a[:, :5]}, None, r"'phi' has shape \(5, 5\), but 'm' gives nc"),  # RF04
    (None, {"phi0": "abc"}, r"'phi0' is 'abc', not a finite number"),               # RF05
    (None, {"mut": None}, r"'mut' is None, not a finite number"),                   # RF06
    (None, {"info": 5}, r"'info' is 5, not a mapping"),                             # RF07
    ({"Ps": lambda a: a.astype(str)}, None, r"'Ps' holds <U\d+ values"),            # RF08
    ({"t": lambda a: a[:2]}, None, r"'x' has shape \(5, \d+\), but 't' gives t = 2"),  # RF10
    ({"x": lambda a: np.full_like(a, np.nan)}, None, r"'x' holds non-finite"),      # RF11
])
def test_a_damaged_piston_result_is_refused_on_load(piston_file, tmp_path, arrays, meta,
                                                    match):
    bad = _edit(piston_file, tmp_path / "bad.npz", arrays, meta)
    with pytest.raises(InputError, match=match):
        PistonResult.load(bad)


def test_an_intact_piston_result_still_loads(piston_file):
    r = PistonResult.load(piston_file)
    assert r.summary()["ncells"] == r.m.size


@pytest.mark.parametrize("arrays, meta, match", [
    (None, {"D": True}, r"'D' is True, not a number"),                              # RF14
    (None, {"D": float("nan")}, r"'D' is nan, not a finite number"),                # RF12
    ({"T": lambda a: a[:, :3]}, None, r"'T' has shape \(\d+, 3\), but 'grain_r'"),  # XF03
])
def test_a_damaged_wave_result_is_refused_on_load(wave_file, tmp_path, arrays, meta, match):
    bad = _edit(wave_file, tmp_path / "bad.npz", arrays, meta)
    with pytest.raises(InputError, match=match):
        fh.WaveResult.load(bad)


def test_export_of_a_damaged_wave_is_exit_2(wave_file, tmp_path, capsys):
    """XF03/XF04: exit 3 (meshio's ValueError) and exit 0 before."""
    for i, meta in enumerate(({"D": float("nan")}, None)):
        arrays = None if meta else {"T": lambda a: a[:, :3]}
        bad = _edit(wave_file, tmp_path / f"bad{i}.npz", arrays, meta)
        assert main(["export", str(bad), "--out", str(tmp_path / f"x{i}"),
                     "--no-figures"]) == 2
        assert "is damaged" in capsys.readouterr().err
        assert not (tmp_path / f"x{i}").exists()
