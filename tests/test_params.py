"""Parameters: presets, validation, TOML round trip, overrides."""

import dataclasses

import pytest

import femhotspot as fh
from femhotspot import HMX
from femhotspot.config import RunConfig, apply_overrides, load_config, save_config


def test_hmx_preset_values_and_sources():
    assert HMX.solid.rhos0 == 1900.0 and HMX.solid.akto == 1.35e10 and HMX.solid.N == 9.8
    assert HMX.compaction.sigma0 == 6.0e6 and HMX.compaction.cf == 0.913
    assert HMX.grain.R0 == 25e-6 and HMX.grain.Y == 0.37e9 and HMX.grain.k == 0.502
    for sec in (HMX.solid, HMX.compaction, HMX.grain):
        for f in dataclasses.fields(sec):
            assert f.metadata.get("source"), f.name
            assert "unit" in f.metadata


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        HMX.solid.rhos0 = 1.0


def test_material_toml_round_trip(tmp_path):
    m = HMX.replace(compaction__muc=50.0, grain__R0=40e-6)
    fh.save_material(m, tmp_path / "m.toml")
    assert fh.load_material(tmp_path / "m.toml") == m


def test_unknown_material_key_names_nearest(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[compaction]\nsigma = 5e6\n")
    with pytest.raises(ValueError, match="compaction.sigma0"):
        fh.load_material(p)
    with pytest.raises(ValueError, match="did you mean"):
        HMX.replace(grain__R=1e-5)
    p.write_text("[compactoin]\nsigma0 = 5e6\n")
    with pytest.raises(ValueError, match=r"\[compaction\]"):
        fh.load_material(p)


@pytest.mark.parametrize("change,match", [
    ({"solid__rhos0": -1.0}, "solid.rhos0"),
    ({"compaction__kap": 2.0}, r"compaction.kap .* \(0, 1\)"),
    ({"grain__nu": 0.6}, "grain.nu"),
    ({"solid__N": float("nan")}, "solid.N"),
])
def test_out_of_range_material(change, match):
    with pytest.raises(ValueError, match=match):
        HMX.replace(**change)


def test_config_round_trip_and_overrides(tmp_path):
    cfg = apply_overrides(RunConfig(), ["wave.up=500", "hotspot.nr=50", "compaction.muc=80"])
    assert cfg.wave.D is None and cfg.wave.up == 500
    save_config(cfg, tmp_path / "c.toml")
    assert load_config(tmp_path / "c.toml") == cfg
    back = apply_overrides(cfg, ["wave.D=900"])
    assert back.wave.up is None and back.wave.D == 900
    with pytest.raises(ValueError, match="hotspot.nr"):
        apply_overrides(cfg, ["hotspot.nrr=3"])
    with pytest.raises(ValueError, match="section.key=value"):
        apply_overrides(cfg, ["nr=3"])
    with pytest.raises(ValueError, match="hotspot.element"):
        apply_overrides(cfg, ["hotspot.element='P3'"])
    with pytest.raises(ValueError, match="integer"):
        apply_overrides(cfg, ["hotspot.nr=2.5"])
