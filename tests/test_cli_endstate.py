"""The endstate, cj and hugoniot commands."""

import json
import subprocess
import sys

import pytest

from femhotspot.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", *args],
                          capture_output=True, text=True)


def test_endstate_json_keys(capsys):
    assert main(["endstate", "--D", "748.2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("D", "up", "phi", "phit", "rhos", "Ps", "T_bulk", "regime"):
        assert key in data
    assert abs(data["up"] - 106.08) < 0.02 and data["regime"] == "single"
    # every number carries its unit
    assert data["units"]["D"] == "m/s" and data["units"]["Ps"] == "Pa"
    assert set(data["units"]) == set(data) - {"roots", "units"}


def test_endstate_json_two_wave_reports_the_piston_speed_and_both_waves(capsys):
    assert main(["endstate", "--up", "60", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["up"] == 60.0                                # not 59.999999999995225
    assert data["regime"] == "two-wave" and "roots" not in data
    assert abs(data["D_precursor"] - 748.173) < 1e-3 and data["units"]["D_precursor"] == "m/s"
    assert data["precursor"]["u"] < data["plastic"]["u"]
    assert abs(data["plastic"]["u"] - 60.0) < 1e-9 * 60.0
    # and the repr shows the precursor, not only the headline (plastic-wave) numbers
    import femhotspot as fh

    assert "precursor=WaveState(D=748.17" in repr(fh.end_state(up=60.0))


def test_endstate_up_inverse(capsys):
    assert main(["endstate", "--up", "1052.7", "--json"]) == 0
    assert abs(json.loads(capsys.readouterr().out)["D"] - 3500) < 0.2


@pytest.mark.parametrize("args", [
    ["endstate", "--D", "-1"],
    ["endstate", "--D", "500", "--phi0", "0.95"],
    ["endstate", "--D", "800", "--phi0", "0.6"],
    ["endstate", "--D", "nan"],
    ["endstate"],
    ["endstate", "--D", "800", "--up", "100"],
    ["endstate", "--D", "abc"],
])
def test_bad_input_exit_2_one_line(args):
    r = run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert r.stdout == ""


def test_up_below_limit_shows_both_waves():
    r = run("endstate", "--up", "50")
    assert r.returncode == 0, r.stderr
    assert "two-wave" in r.stdout and "precursor D = 748.173 m/s" in r.stdout
    r = run("run", "--up", "50", "--out", "x", "--quiet")
    assert r.returncode == 2 and "106.07" in r.stderr


def test_hugoniot_writes_csv_png(tmp_path, capsys):
    out = tmp_path / "h"
    assert main(["hugoniot", "--phi0", "0.81", "--out", str(out), "--n", "8"]) == 0
    lines = (out / "hugoniot.csv").read_text().splitlines()
    assert lines[0].startswith("D [m/s],up [m/s]") and len(lines) == 9
    assert (out / "hugoniot.png").stat().st_size > 1000
    assert (out / "hugoniot_solid.csv").exists()
    # no clobbering without --force
    assert main(["hugoniot", "--out", str(out), "--n", "8"]) == 2
    assert main(["hugoniot", "--out", str(out), "--n", "8", "--force", "--quiet"]) == 0


def test_presets_lists_every_preset_with_its_source(capsys):
    import femhotspot as fh
    from femhotspot.grain.enthalpy import HEAT_CAPACITIES

    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    for name in [*fh.KINETICS, *fh.MATERIALS, *HEAT_CAPACITIES]:
        assert f"  {name}: " in out, name
    assert "LA-UR-01-3499" in out and "not given by Henson" in out
    assert main(["presets", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kinetics"]["rogers"]["E"] == fh.KINETICS["rogers"].E
    assert data["materials"]["HMX"]["grain"]["R0"] == fh.HMX.grain.R0


def test_help_has_a_description_and_defaults():
    r = run("endstate", "--help")
    assert r.returncode == 0
    assert "end state for a wave speed D or piston speed up." in r.stdout
    assert "initial solid volume fraction (default: 0.81)" in r.stdout


def test_a_reader_that_stops_early_is_not_an_error():
    """W14: `endstate --json | head` sometimes printed 'femhotspot: error: [Errno 32]
    Broken pipe'.  The reader here closes the pipe before anything is written."""
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-m", "femhotspot.cli", "endstate", "--D",
                          "748.0", "--json"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    rc = p.wait(timeout=120)
    assert err == "" and rc in (0, 141), (rc, err)


def test_piston_json_records_the_settings_that_ran(tmp_path):
    """RC18: --right wall --set piston.right=free ran free, and piston.json said wall."""
    import json

    from femhotspot.cli import main

    out = tmp_path / "o"
    assert main(["piston", "--quiet", "--out", str(out), "--up", "200", "--t-end", "2e-7",
                 "--right", "wall", "--set", "piston.right=free"]) == 0
    d = json.loads((out / "piston.json").read_text())
    assert d["right"] == "free" and d["given"]["right"] == "wall"
    assert 'right = "free"' in (out / "config.toml").read_text()


def test_a_usage_error_names_the_program_once(capsys):
    """issue 34 item 12: 'femhotspot: error: femhotspot: unrecognized arguments'."""
    from femhotspot.cli import main

    assert main(["endstate", "--quiet", "--D", "748"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("femhotspot: error: unrecognized arguments: --quiet")
    assert err.count("femhotspot:") == 1


def test_an_out_folder_with_a_slash_is_printed_once(tmp_path, capsys, monkeypatch):
    """issue 34 item 12: '--out weak/' printed 'wrote weak//'."""
    from femhotspot.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["run", "--up", "300", "--set", "hotspot.model=none", "--no-figures",
                 "--out", "weak/"]) == 0
    out = capsys.readouterr().out
    assert "weak//" not in out and "wrote weak/" in out


def test_every_command_module_imports_what_its_commands_call(tmp_path, capsys):
    """The CLI is a package (issue 32 item 3): a command's lazy import of the library
    resolves inside femhotspot.cli only when it runs, so each command group runs one
    cheap command here (compare and fit-quasistatic had no CLI test of their own)."""
    import ast
    from pathlib import Path

    import femhotspot.cli as cli

    local = {"_common", "wave", "piston", "analysis"}
    for f in Path(cli.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                assert node.module.split(".")[0] in local, (f.name, node.lineno,
                                                            node.module)
    assert main(["compare", "--up", "300", "--nr", "8,16", "--quiet",
                 "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c" / "compare.csv").is_file()
    data = tmp_path / "q.csv"
    data.write_text("phi,beta\n0.75,1.2e7\n0.81,2.6e7\n0.94,1.2e8\n0.95,1.3e8\n")
    assert main(["fit-quasistatic", str(data), "--quiet", "--out",
                 str(tmp_path / "q")]) == 0


def test_cj_command_prints_the_beds_cj_state(capsys):
    """femhotspot cj: the bed's CJ state from HMX_JWL, what chapman_jouguet gives."""
    import femhotspot as fh
    from femhotspot.eos.products import HMX_JWL, chapman_jouguet

    assert main(["cj", "--phi0", "0.73", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = chapman_jouguet(HMX_JWL, 0.73 * fh.HMX.solid.rhos0)
    assert data["D_CJ"] == ref.D and data["P_CJ"] == ref.P and data["rho_CJ"] == ref.rho
    assert data["units"]["D_CJ"] == "m/s" and "Souers" in data["source"]
    assert main(["cj"]) == 0
    assert "outside its fit" in capsys.readouterr().out
    assert main(["cj", "--phi0", "1.5"]) == 2
    assert "--phi0 = 1.5 must be in (0, 1]" in capsys.readouterr().err
