"""Hostile trials of ../shared/TRIALS.md that did not hold (issue 21), one test each:
bad input is one clear InputError (CLI: exit 2), nothing is silently replaced, and an
extreme input says that it is one.  The trial's id is in each test's name or comment."""

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.config import RunConfig, apply_overrides
from femhotspot.errors import ExtrapolationWarning, InputError
from femhotspot.studies.sweep import sweep
from femhotspot.transient import solve_piston


def cli(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


# --------------------------------------------------------------- ignition API
@pytest.mark.parametrize("kw, match", [
    (dict(nr=1), "nr = 1"),                       # IG33
    (dict(scheme="rk4"), "scheme"),               # IG39
    (dict(dlnk=0), "dlnk"),                       # IG40 (hung)
    (dict(dreacted=-1), "dreacted"),              # IG41
    (dict(tol=0), "tol"),                         # IG42 (a misleading runaway message)
    (dict(melting="no"), "melting"),              # IG45 (a truthy string)
    (dict(model="fe"), "model"),
])
def test_hotspot_ignition_names_its_bad_argument(kw, match):
    with pytest.raises(InputError, match=match):
        fh.hotspot_ignition(900.0, 1e-6, 10e-6, **kw)


@pytest.mark.parametrize("kw, match", [
    (dict(T_lo=5000.0, T_hi=4000.0), "T_lo < T_hi"),     # IG47
    (dict(rtol=float("nan")), "rtol"),                  # IG49
    (dict(rtol=-1.0), "rtol"),                          # IG50 (endless)
    (dict(rtol=0.0), "rtol"),                           # IG51 (endless)
])
def test_critical_hotspot_refuses_a_bad_bracket(kw, match):
    with pytest.raises(InputError, match=match):
        fh.critical_hotspot(1e-6, **kw)


# ----------------------------------------------------------------- piston API
@pytest.mark.parametrize("kw, match", [
    (dict(cfl=0.0), "cfl"), (dict(cfl=float("nan")), "cfl"),       # PA37, PA39
    (dict(cfl=1.5), "cfl"), (dict(cfl=5.0), "cfl"),                # PA40, PA41
    (dict(q_quad=-1.0), "q_quad"), (dict(q_lin=float("nan")), "q_lin"),  # PA42, PA43
    (dict(tension=float("inf")), "tension"),
])
def test_solve_piston_refuses_what_the_cli_refuses(kw, match):
    with pytest.raises(InputError, match=match):
        solve_piston(200.0, 2e-8, **kw)


def test_solve_piston_takes_the_configurations_spelling_of_no_grain():     # PA46
    r = solve_piston(200.0, 2e-8, grain="none", snapshots=3)
    assert r.T_grain_max is None


# ------------------------------------------------------- ignition-threshold CLI
@pytest.mark.parametrize("args, match", [
    (["--kinetics", "inert"], "inert"),                          # IT06
    (["--set", 'hotspot.model="none"'], "grain model"),          # IT17
])
def test_threshold_does_not_replace_what_the_user_set(tmp_path, args, match):
    r = cli("ignition-threshold", "--quiet", "--out", "t", "--up-max", "300", "--rtol",
            "0.5", *args, cwd=tmp_path)
    assert r.returncode == 2 and match in r.stderr, r.stderr
    assert not (tmp_path / "t").exists()


# ------------------------------------------------------------ materials, keys
def test_save_material_takes_a_preset_name(tmp_path):                      # EM40
    fh.save_material("HMX", tmp_path / "m.toml")
    assert fh.load_material(tmp_path / "m.toml") == fh.HMX


def test_a_wrong_case_key_gets_its_hint():                                 # R44
    with pytest.raises(InputError, match="did you mean 'wave.D'"):
        fh.load_config(None, ["wave.d=800"])


def test_a_field_given_as_a_section_gets_its_hint():                       # P34
    with pytest.raises(InputError, match="grain__R0"):
        fh.HMX.replace(R0=1e-5)


# ------------------------------------------------------------- damaged files
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("saved")
    fh.solve_wave(up=300.0, grain=None).save(d / "result.npz")
    return d / "result.npz"


def _rewrite(src, dst, change):
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    np.savez(dst, **arrays)


@pytest.mark.xdist_group("test_trials.saved")  # its module fixture, once
def test_a_result_with_a_damaged_profile_is_bad_input(saved, tmp_path):    # X07
    def cut(a):
        a["rhos"] = a["rhos"][:5]
    _rewrite(saved, tmp_path / "badshape.npz", cut)
    r = cli("export", "badshape.npz", "--out", "x", "--no-figures", cwd=tmp_path)
    assert r.returncode == 2 and "damaged" in r.stderr and "rhos" in r.stderr, r.stderr
    assert not (tmp_path / "x").exists()


@pytest.mark.xdist_group("test_trials.saved")  # its module fixture, once
def test_a_result_with_damaged_metadata_is_bad_input(saved, tmp_path):     # X10
    def meta(a):
        m = json.loads(str(a["__meta__"]))
        m["D"] = "fast"
        a["__meta__"] = np.array(json.dumps(m))
    _rewrite(saved, tmp_path / "badmeta.npz", meta)
    r = cli("export", "badmeta.npz", "--out", "x", "--no-figures", cwd=tmp_path)
    assert r.returncode == 2 and "damaged" in r.stderr and "'D'" in r.stderr, r.stderr


def test_a_binary_csv_is_bad_input(tmp_path):                              # Q11
    (tmp_path / "binary.csv").write_bytes(b"\x00\x01\xff\xfe\x80" * 50)
    r = cli("fit-quasistatic", "binary.csv", "--out", "q", cwd=tmp_path)
    assert r.returncode == 2 and "not a text CSV" in r.stderr, r.stderr


@pytest.mark.parametrize("text, code, match", [
    ("t,up,extra\n0,200,1\n1e-7,200,1\n", 2, "exactly two"),                # PT12
    ("up,t\n200,0\n200,2e-7\n", 0, ""),                                    # PT13
])
def test_an_up_table_is_read_by_its_header(tmp_path, text, code, match):
    (tmp_path / "t.csv").write_text(text)
    r = cli("piston", "--quiet", "--out", "o", "--t-end", "5e-8", "--length", "2e-4",
            "--up-table", "t.csv", cwd=tmp_path)
    assert r.returncode == code and match in r.stderr, r.stderr


# ----------------------------------------------------- extreme physics inputs
@pytest.mark.parametrize("call", [
    lambda: fh.end_state(up=2e4),                                          # XP03
    lambda: fh.end_state(D=1e6),                                           # XP04
    lambda: fh.shock_jump(D=1e6),                                          # XP05
    lambda: fh.hotspot_ignition(1e5, 1e-6, 1e-5, nr=8, t_end=1e-12),       # XP10
])
def test_extreme_states_say_they_extrapolate(call):
    with pytest.warns(ExtrapolationWarning, match="extrapolates"):
        call()


def test_ordinary_states_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExtrapolationWarning)
        fh.end_state(up=1000.0)
        fh.shock_jump(D=3500.0)


def test_a_wave_speed_far_above_the_range_is_not_called_too_slow():        # E05
    with pytest.raises(InputError, match="far above"):
        fh.end_state(D=1e30)


def test_quiet_means_quiet_and_a_warning_is_one_line(tmp_path):             # NP06
    args = ("run", "--set", 'hotspot.model="fd"', "--set", 'hotspot.variant="listing"',
            "--set", "hotspot.nr=30", "--no-figures")
    r = cli(*args, "--quiet", "--out", "q", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r = cli(*args, "--out", "v", cwd=tmp_path)
    lines = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert r.returncode == 0 and len(lines) == 1, r.stderr
    assert lines[0].startswith("femhotspot: warning: ") and "ledger" in lines[0]


# ---------------------------------------------------- piston runs that cannot end
@pytest.mark.parametrize("kw, match", [
    (dict(up=200.0, t_end=2e-7, right="wall", length=1e-5, ncells=40), "travel"),  # PC35b
    (dict(up=200.0, t_end=6e-8, right="wall", length=1e-5, ncells=40), "travel"),  # PC35d
    (dict(up=200.0, t_end=1e-6, length=5e-4, ncells=20000, snapshots=999999),
     "memory"),                                                                   # PC41b
    (dict(up=200.0, t_end=1e-4, length=0.5, ncells=400000), "steps"),             # PC24-26
    (dict(up=200.0, t_end=1e-300), "t_end"),                                      # PC10
    (dict(up=200.0, t_end=2e-7, length=1e-10), "length"),                         # PC31
    (dict(up=200.0, t_end=2e-8, kinetics="henson"), "grain"),                     # PC63
])
def test_a_piston_run_that_cannot_end_is_refused_before_it_starts(kw, match):
    up = kw.pop("up")
    with pytest.raises(InputError, match=match):
        solve_piston(up, **kw)


def test_a_short_bed_gets_the_cells_it_needs():                             # PC32
    r = solve_piston(200.0, 2e-9, length=1e-5, snapshots=2)
    assert r.m.size == 10


def test_threshold_checks_every_radius_before_it_works(tmp_path):          # IT05b
    r = cli("ignition-threshold", "--quiet", "--out", "t", "--R0", "2.5e-5,0", "--set",
            "hotspot.nr=20", "--up-max", "300", "--rtol", "0.5", cwd=tmp_path, timeout=20)
    assert r.returncode == 2 and "grain.R0" in r.stderr, r.stderr


def test_a_sweep_axis_of_a_hundred_million_values_is_refused(tmp_path):    # S26
    r = cli("sweep", "--up", "200:300:100000000", "--quiet", "--out", "s", cwd=tmp_path,
            timeout=20)
    assert r.returncode == 2 and "at most" in r.stderr, r.stderr
    with pytest.raises(InputError, match="cases"):
        sweep({"up": list(range(1000)), "phi0": [0.8 + 1e-4 * i for i in range(101)]})


def test_grains_larger_than_the_wave_are_flagged():                        # XP13
    with pytest.warns(ExtrapolationWarning, match="continuum"):
        fh.solve_wave(up=300.0, material=fh.HMX.replace(grain__R0=1.0))


def test_a_stopped_piston_reports_no_wave_speed(tmp_path):                  # PA73
    from femhotspot.transient import stop_at

    s = solve_piston(stop_at(200.0, 1e-7), 4e-7, omega_speed=1110.0).summary()
    assert s["wave_speed"] is None and s["Ps_plateau"] >= 0.0
    (tmp_path / "t.csv").write_text("t,up\n0,200\n1e-7,200\n1.01e-7,0\n4e-7,0\n")
    r = cli("piston", "--out", "o", "--t-end", "4e-7", "--omega-speed", "1110",
            "--up-table", "t.csv", cwd=tmp_path)
    assert r.returncode == 0 and "no driven wave" in r.stdout, r.stderr


def test_changing_the_eos_field_points_to_the_solid_classes():             # EM51
    with pytest.raises(InputError, match="MieGruneisenEOS"):
        fh.HMX.replace(solid__eos="mie-gruneisen")


def test_a_subsonic_shock_jump_says_there_is_no_shock():                    # P61
    with pytest.warns(UserWarning, match="no shock"):
        sh = fh.shock_jump(D=100.0)
    assert sh.Ps == 0.0 and sh.u == 0.0


def test_parameters_outside_their_calibrated_range_warn():
    """issue 22 item 4: accepted (allowed range), with a warning users can filter."""
    with pytest.warns(ExtrapolationWarning, match=r"grain\.R0 = 1 m is outside"):
        fh.HMX.replace(grain__R0=1.0)
    mg = fh.MieGruneisenEOS(c0=2423.0, s=1.883)
    with pytest.warns(ExtrapolationWarning, match="compaction parameters are the thesis'"):
        fh.HMX.replace(solid=mg)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExtrapolationWarning)
        fh.HMX.replace(grain__R0=140e-6)                       # the mesoscale studies'
        fh.HMX.replace(solid=mg, compaction__sigma0=5e6)       # the user's own fit


def test_a_string_sweep_axis_is_read_as_the_cli_reads_it():                 # P55
    from femhotspot.studies.sweep import make_cases

    res = sweep({"up": "200,300"}, apply_overrides(RunConfig(), ["hotspot.model=none"]))
    assert [r["up"] for r in res.rows()] == [200.0, 300.0]
    assert len(make_cases({"up": [200.0]}, None)) == 1


def test_a_piston_far_beyond_the_eos_is_bad_input_not_a_numerical_failure():  # S24
    with pytest.raises(InputError, match="beyond the steady model's range"):
        fh.end_state(up=1e9)


def test_a_hot_spot_burnt_far_beyond_measured_states_warns():               # XP15
    kin = fh.Kinetics(name="x", Z=1e10, E=1.5e5, Q=1e12)
    with pytest.warns(ExtrapolationWarning, match="the reacted hot spot"):
        fh.hotspot_ignition(900.0, 1e-6, 1e-5, kinetics=kin, nr=8)


def test_a_table_run_reruns_from_its_config(tmp_path):                      # PT22
    from femhotspot.cli import main

    table = tmp_path / "t.csv"
    table.write_text("t,up\n0,0\n1e-7,300\n2e-7,300\n")
    first, again = tmp_path / "o", tmp_path / "again"
    assert main(["piston", "--quiet", "--t-end", "2e-7", "--up-table", str(table),
                 "--ncells", "60", "--length", "6e-4", "--out", str(first)]) == 0
    assert "up_table" in (first / "config.toml").read_text()
    assert main(["piston", "--quiet", "--config", str(first / "config.toml"),
                 "--out", str(again)]) == 0
    a, b = (fh.PistonResult.load(d / "result.npz") for d in (first, again))
    np.testing.assert_array_equal(a.phi, b.phi)
    with pytest.raises(InputError, match="up_table needs at least two rows"):
        apply_overrides(RunConfig(), ["piston.up_table=[[0.0, 0.0]]"])


def test_an_unknown_field_names_the_nearest_and_lists_them():               # EM11
    with pytest.raises(InputError, match=r"MieGruneisenEOS has no field 'foo'\. Its fields: "
                                         r"rhos0, c0, s"):
        fh.MieGruneisenEOS(foo=1)
    with pytest.raises(InputError, match=r"no field 'r0' \(did you mean 'R0'\?\)"):
        fh.GrainProperties(r0=1e-6)


def test_a_long_piston_run_says_how_long_early(monkeypatch):                 # XP08
    """A run whose pace projects past two minutes says so once, with the numbers (the
    clock is faked: 100 s per reading, so a short run looks slow)."""
    import itertools
    import types

    from femhotspot.transient import controller, lagrangian

    clock = itertools.count(0.0, 100.0)
    fake = types.SimpleNamespace(perf_counter=lambda: float(next(clock)))
    for module in (lagrangian, controller):     # the driver's and the controller's clock
        monkeypatch.setattr(module, "time", fake)
    with pytest.warns(RuntimeWarning, match=r"this piston run will take about .* min at "
                                            r"its present pace \(\d+ steps to t ="):
        solve_piston(300.0, 3e-7, ncells=100, length=1e-3)


def test_a_piston_far_beyond_the_steady_range_is_refused_before_it_runs():   # XP08
    with pytest.raises(InputError, match="the end state's sound speed"):
        solve_piston(1e5, 2e-8)


def test_an_extreme_rate_constant_leaks_no_overflow_warnings():            # XP14
    kin = fh.Kinetics(name="x", Z=1e300, E=1.5e5, Q=2e6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = fh.hotspot_ignition(400.0, 1e-6, 1e-5, kinetics=kin, nr=8)
    assert r.ignited and r.t_ignition < 1e-15


def test_mie_grueneisen_end_state_beyond_its_range_is_bad_input():          # EM15
    mg = fh.HMX.replace(compaction__sigma0=6.0e6 * (1 + 1e-12),
                        solid=fh.MieGruneisenEOS(c0=2423.0, s=1.883))
    with pytest.raises(InputError, match="fastest wave with an end state"):
        fh.end_state(up=1e5, material=mg)


def test_a_one_off_stall_does_not_project_a_long_run(monkeypatch):
    """issue 34 item 7: the first grain or reacting step compiles its kernel (~20 s);
    one slow window projected 27 min for a run that took 45 s.  A stall of 1000 s in
    the first window and a fast pace after it: no warning."""
    import itertools
    import types
    import warnings

    from femhotspot.transient import controller, lagrangian

    clock = itertools.chain([0.0, 0.0, 0.0, 1000.0], itertools.count(1000.0, 1e-4))
    fake = types.SimpleNamespace(perf_counter=lambda: float(next(clock)))
    for module in (lagrangian, controller):     # the driver's and the controller's clock
        monkeypatch.setattr(module, "time", fake)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        solve_piston(300.0, 3e-7, ncells=100, length=1e-3)
