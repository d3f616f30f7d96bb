"""Grain sizes as the field quotes them (issue 34 item 3): a bed is quoted by its grain
diameter ("a 100 um HMX bed"); the model's parameter is the radius R0.  grain.d50 and
--d50 take the diameter (R0 = d50 / 2), and every printed size says which it is."""

import pytest

from femhotspot.cli import main
from femhotspot.config import apply_overrides, load_config
from femhotspot.errors import InputError


def test_d50_is_the_diameter(tmp_path):
    assert load_config(None, ["grain.d50=100e-6"]).grain.R0 == pytest.approx(50e-6)
    f = tmp_path / "c.toml"
    f.write_text("[grain]\nd50 = 100e-6\n")
    assert load_config(f).grain.R0 == pytest.approx(50e-6)
    # an override replaces an earlier radius
    cfg = apply_overrides(load_config(None, ["grain.R0=30e-6"]), ["grain.d50=20e-6"])
    assert cfg.grain.R0 == pytest.approx(10e-6)
    f.write_text("[grain]\nd50 = 100e-6\nR0 = 50e-6\n")
    with pytest.raises(InputError, match="give grain.R0 .* or grain.d50 .*, not both"):
        load_config(f)
    with pytest.raises(InputError, match="grain.d50 = -1 must be a diameter > 0"):
        load_config(None, ["grain.d50=-1"])


def test_a_sweep_over_diameters_runs_their_radii():
    from femhotspot.studies.sweep import make_cases

    cases = make_cases({"d50": [100e-6, 50e-6]}, load_config(None))
    assert [c.config.grain.R0 for c in cases] == pytest.approx([50e-6, 25e-6])
    assert [c.params["d50"] for c in cases] == [100e-6, 50e-6]


def test_threshold_takes_diameters_and_prints_both(tmp_path, monkeypatch, capsys):
    from femhotspot.studies import threshold as thr

    seen = []

    def probe(cfg, *args):
        seen.append(cfg["grain"]["R0"])
        return {"status": "ok", "summary": {"ignited": cfg["wave"]["up"] > 150.0,
                                            "t_ignition": None, "T_peak": 1.0}}

    monkeypatch.setattr(thr, "run_case", probe)
    assert main(["ignition-threshold", "--d50", "100e-6", "--no-grid-check", "--rtol",
                 "0.1", "--out", str(tmp_path / "t")]) == 0
    assert seen and all(r == pytest.approx(50e-6) for r in seen)
    line = [ln for ln in capsys.readouterr().out.splitlines() if "threshold" in ln][-1]
    assert "R0 = 50 um (radius; diameter 100 um)" in line
    assert main(["ignition-threshold", "--d50", "1e-4", "--R0", "5e-5", "--out",
                 str(tmp_path / "u")]) == 2
    assert "not both" in capsys.readouterr().err


def test_a_diameter_axis_has_its_unit():
    """A sweep over d50 heads its column ``d50 [m]`` and its figures' legends in um, as
    an R0 axis does (it had no unit: the legends read ``d50 = 5e-05``)."""
    from femhotspot.plot.sweep import label_of
    from femhotspot.studies.sweep import axis_unit

    assert axis_unit("d50") == "m" == axis_unit("R0")
    assert label_of(["d50"], [5e-5], {"d50": axis_unit("d50")}) == "d50 = 50 um"
