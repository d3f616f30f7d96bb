"""Ignition in the coupled steady wave and the critical piston speed.

The ledger with chemistry is asserted at 1e-10 (each stage's residual is 1e-12
relative; the march takes a few thousand stages).
"""

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.config import apply_overrides, load_config
from femhotspot.errors import InputError
from femhotspot.material.kinetics import Kinetics

HMX = fh.HMX


# --------------------------------------------------- inert = unchanged (1e-12)
def test_inert_kinetics_leaves_every_result_unchanged():
    ref = fh.solve_wave(up=300.0, grain="fem", nr=30)
    for kin in (fh.KINETICS["inert"], Kinetics(name="off", Z=0.0, Q=0.0, E=1e5)):
        got = fh.solve_wave(up=300.0, grain="fem", nr=30, kinetics=kin)
        assert got.reacted is None
        for name in ("T", "march_T_max", "phi", "T_bulk"):
            assert np.array_equal(getattr(got, name), getattr(ref, name)), name
        s0, s1 = ref.summary(), got.summary()
        assert s1["T_peak"] == s0["T_peak"] and "ignited" not in s1


# ---------------------------------------------------------- coupled wave
def test_coupled_reacting_wave_ledger_and_ignition():
    r = fh.solve_wave(up=400.0, grain="fem", nr=30, kinetics="henson")
    s = r.summary()
    assert s["ignited"] and s["t_ignition"] > 0 and s["xi_ignition"] < 0
    assert s["reacted_max"] >= 0.5 and r.reacted.shape == r.T.shape
    # grain energy = deposited bulk heat + Q x reacted mass (FE, lumped: exact)
    assert s["energy_error_max"] < 1e-10
    # and a slow wave that does not ignite in the zone keeps reacting in the dwell
    small = HMX.replace(grain__R0=12.5e-6)
    slow = fh.solve_wave(up=106.1, grain="fem", nr=30, kinetics="henson", dwell=1e-4,
                         material=small)
    ss = slow.summary()
    assert not ss["ignited"] and slow.dwell_t is not None
    assert slow.dwell_reacted_max[-1] >= slow.march_reacted_max[-1]


def test_the_march_names_and_honours_its_ignition_criterion():
    """hotspot.ignition: "local" (default, a node reacted 0.5) is met first; the
    localization sphere's reacted mass passes 1e-3 and 1e-2 later (at 400 m/s, seen:
    175, 231, 446 ns; the hot spot holds 12 % of the sphere's mass at the end, and
    the burnt mass stays below 2 % within the zone); "runaway" needs its level."""
    kw = dict(up=400.0, grain="fem", nr=30, kinetics="henson")
    loc = fh.solve_wave(**kw).summary()
    assert loc["ignition_criterion"] == "local" and loc["ignition_threshold"] == 0.5
    t = [loc["t_ignition"]]
    for thr in (1e-3, 1e-2):
        s = fh.solve_wave(**kw, ignition="mass", ignition_threshold=thr).summary()
        assert s["ignition_criterion"] == "mass" and s["ignition_threshold"] == thr
        assert s["ignited"]
        t.append(s["t_ignition"])
    assert t[0] < t[1] < t[2], t
    with pytest.raises(InputError, match="ignition_threshold"):
        fh.solve_wave(**kw, ignition="runaway")


def test_ignition_time_does_not_depend_on_the_head_perturbation():
    """t_ignition and xi_ignition are measured from the wave's reference point (1 % of
    the phi rise), not from the head that the perturbation places: at 500 m/s with
    Henson kinetics they were 172.7 / 234.6 / 296.4 ns for 1e-4 / 1e-5 / 1e-6.  Seen
    now: 88.880, 88.883, 88.883 ns (the march's steps differ: 4e-5); asserted 1e-3."""
    from femhotspot.config import BulkNumerics

    s = [fh.solve_wave(up=500.0, grain="fem", nr=30, kinetics="henson",
                       bulk=BulkNumerics(head_perturbation=hp)).summary()
         for hp in (1e-4, 1e-5, 1e-6)]
    for key in ("t_ignition", "xi_ignition"):
        ref = s[0][key]
        assert all(abs(x[key] - ref) < 1e-3 * abs(ref) for x in s), key
    # since the head, the time grows by the translation (62 ns per decade)
    heads = [x["t_ignition_from_head"] for x in s]
    assert heads[0] < heads[1] < heads[2] and heads[2] - heads[0] > 1e-7


def test_threshold_moves_with_grain_size_and_porosity():
    """Henson kinetics, R0 = 12.5 um: a threshold inside the steady range.

    Grain size: smaller grains make smaller hot spots that cool faster (conduction time
    ~ R0^2), so they need a faster piston; larger grains a slower one.
    Volume fraction: in this model the hot spot's volume grows in proportion to the
    compaction energy (rc^3 = rc0^3 + rhos r0^3 E_c / PY), so its temperature depends
    little on how much compaction energy there is and mostly on how fast it arrives
    and on the compression heat; at a fixed piston speed a denser bed carries a faster,
    stiffer wave (165 m/s: D = 1198 against 975 m/s, Ps 330 against 258 MPa) and a
    shorter zone, so it heats its hot spots faster and ignites at a lower piston speed.
    (The experimental ordering -- porous beds more sensitive -- rests on mechanisms
    this model does not have and is usually stated at fixed pressure, not piston
    speed.)  Both checked at the bracket's ends, one probe each, ignition being
    monotone in up."""
    from femhotspot.studies.threshold import ignition_threshold

    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=16", "grain.R0=12.5e-6"])
    # from 115 m/s: the probe at the single-wave limit alone takes a minute
    ref = ignition_threshold(base, rtol=0.03, up_lo=115.0, up_hi=600.0, executor=2,
                             grid_check=False)
    assert ref.up_threshold is not None and not ref.below_steady_range
    assert ref.width <= 0.03 * ref.up_hi
    ups = [p["up"] for p in ref.probes]
    flags = [p["ignited"] for p in sorted(ref.probes, key=lambda p: p["up"])]
    assert flags == sorted(flags), "ignition not monotone in up"
    assert min(ups) < ref.up_lo <= ref.up_hi < max(ups) or ref.up_hi == max(ups)

    def ignites(cfg, up):
        return fh.solve(apply_overrides(cfg, [f"wave.up={up}"])).summary()["ignited"]

    assert not ignites(apply_overrides(base, ["grain.R0=6.25e-6"]), ref.up_hi)
    assert ignites(apply_overrides(base, ["grain.R0=25e-6"]), ref.up_lo)
    assert ignites(apply_overrides(base, ["wave.phi0=0.85"]), ref.up_hi)


def test_run_command_writes_reacted_everywhere(tmp_path, capsys):
    """`run` with kinetics: summary keys, reacted in result.npz, grain.vtu and the series
    (read back with VTK, as ParaView would), and the ignition figure."""
    import json

    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    from femhotspot.cli import main

    out = tmp_path / "burn"
    assert main(["run", "--up", "400", "--set", "kinetics.preset=henson", "--set",
                 "hotspot.nr=20", "--no-figures", "--out", str(out)]) == 0
    assert "ignition (henson)" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    for k in ("ignited", "t_ignition", "xi_ignition", "r_ignition", "reacted_max"):
        assert k in s["summary"] and k in s["units"]
    r = fh.WaveResult.load(out / "result.npz")
    assert r.reacted is not None and r.reacted.max() >= 0.5
    rd = vtk.vtkXMLUnstructuredGridReader()
    rd.SetFileName(str(out / "grain.vtu"))
    rd.Update()
    got = vtk_to_numpy(rd.GetOutput().GetPointData().GetArray("reacted"))
    assert np.allclose(got, r.reacted.ravel())
    first = sorted((out / "grain_series").glob("*.vtu"))[-1]
    rd.SetFileName(str(first))
    rd.Update()
    assert rd.GetOutput().GetPointData().GetArray("reacted") is not None
    from femhotspot.plot import ignition_figure

    ignition_figure(r, tmp_path / "ignition.png")
    assert (tmp_path / "ignition.png").stat().st_size > 1000


def test_ignition_threshold_command(tmp_path):
    import csv

    from femhotspot.cli import main

    out = tmp_path / "thr"
    # --up-min 120: the probe at the single-wave limit (a 13 mm reacting zone) alone
    # takes a minute; the limit's own case is tested with stand-in probes below
    assert main(["ignition-threshold", "--R0", "12.5e-6", "--set", "hotspot.nr=12",
                 "--rtol", "0.1", "--up-min", "120", "--up-max", "400", "--quiet",
                 "--no-grid-check", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "threshold.csv").open()))
    assert len(rows) == 1 and float(rows[0]["up_threshold [m/s]"]) > 120.0
    assert (out / "threshold.png").exists() and (out / "threshold.json").exists()
    # a second run into the same folder is refused, the first results kept
    assert main(["ignition-threshold", "--R0", "12.5e-6", "--quiet", "--out",
                 str(out)]) == 2
    assert (out / "threshold.csv").exists()


def test_sweep_csv_carries_the_ignition_columns(tmp_path):
    from femhotspot.studies.sweep import sweep

    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=12"])
    res = sweep({"up": [106.1, 400.0]}, base, folder=tmp_path / "s")
    res.to_csv(tmp_path / "summary.csv")
    text = (tmp_path / "summary.csv").read_text()
    assert "ignited" in text and "t_ignition" in text
    assert all(rec["status"] == "ok" for rec in res.records.values())
    rows = res.rows()
    assert [bool(r["ignited"]) for r in rows] == [s["ignited"] for s in
                                                  (rec["summary"] for rec in
                                                   (res.records[c.key] for c in res.cases))]
    # what "ignited" means travels with it, and the head-measured time is monotone
    assert all(r["ignition_criterion"] == "local" and r["ignition_threshold"] == 0.5
               for r in rows)
    assert "ignition_criterion" in text.splitlines()[0]
    lit = [r for r in rows if r["ignited"]]
    assert lit and all(r["t_ignition_from_head"] >= r["t_ignition"] for r in lit)
    # a table of steady waves has no piston-only columns (they were all NaN)
    assert not {"x_ignition", "t_ignition_all", "ignition_delay"} & set(rows[0])
    assert "x_ignition" not in text.splitlines()[0]


def test_piston_cells_ignite_and_keep_their_ledger():
    """The transient solver's per-cell spheres react too (batched): a 500 m/s piston
    with Henson kinetics ignites parcels; each cell's grain energy = bulk thermal
    energy + Q x reacted mass; inert kinetics change nothing.  The bed (1.6 mm) is
    longer than start_length (0.917 mm), so developed parcels ignite in the window."""
    from femhotspot.transient import solve_piston

    kw = dict(t_end=0.15e-6, length=0.6e-3, grain="fem", nr=10, snapshots=20)
    inert = solve_piston(500.0, **kw)
    same = solve_piston(500.0, kinetics="inert", **kw)
    assert np.array_equal(inert.T_grain_max, same.T_grain_max)
    assert inert.t_ignition is None and "ignited" not in inert.summary()
    kw = dict(t_end=0.6e-6, length=1.6e-3, ncells=400, grain="fem", nr=10, snapshots=30)
    r = solve_piston(500.0, kinetics="henson", **kw)
    s = r.summary()
    assert s["ignited"] and 0 < s["t_ignition"] < kw["t_end"]
    # the run distance: where the first igniting parcel started, beyond start_length
    assert s["x_ignition"] == pytest.approx(s["m_ignition"] / (0.81 * 1900.0), rel=1e-12)
    assert s["start_length"] <= s["x_ignition"] < kw["length"]
    assert r.reacted_max.shape == r.T_grain_max.shape
    assert r.info["grain_ledger_error"] < 1e-10
    assert s["ignition_criterion"] == "local" and s["ignition_threshold"] == 0.5
    # the hydrodynamics does not see the chemistry (one-way coupling)
    plain = solve_piston(500.0, **kw)
    assert np.array_equal(r.phi, plain.phi)
    # stopped at the first snapshot after that ignition: the same run up to there
    st = solve_piston(500.0, kinetics="henson", stop_at_ignition=True, **kw)
    ss = st.summary()
    assert st.info["stopped_at_ignition"] and ss["stopped_at_ignition"]
    assert not s["stopped_at_ignition"]
    k = st.t.size
    assert k < r.t.size and np.array_equal(st.t, r.t[:k])
    assert r.t[k - 2] < ss["t_ignition"] <= st.t[-1]
    assert ss["t_ignition"] == s["t_ignition"] and ss["x_ignition"] == s["x_ignition"]
    assert np.array_equal(st.phi, r.phi[:k]) and np.array_equal(st.T_grain_max,
                                                                 r.T_grain_max[:k])
    assert st.info["grain_ledger_error"] < 1e-10
    # stopped at the first developed ignitions: their delays are the start-up's (63-65
    # ns against the developed ~95 ns), and no developed delay is claimed
    assert ss["ignition_delay"] is None and ss["ignition_delay_note"]
    # first ignition anywhere: never later than among the settled parcels
    assert s["t_ignition_all"] <= s["t_ignition"] and 0 <= s["x_ignition_all"] < kw["length"]
    with pytest.raises(InputError, match="stop_at_ignition = True needs reacting grains"):
        solve_piston(500.0, stop_at_ignition=True, **kw)


def test_threshold_probes_on_dask_match_serial():
    """The bisection's probes go through any executor: a Dask cluster on loopback gives
    the same bracket as the serial run with the same number of probes per round."""
    import pytest

    distributed = pytest.importorskip("dask.distributed")
    from femhotspot.studies.threshold import ignition_threshold

    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=12", "grain.R0=12.5e-6"])
    kw = dict(rtol=0.3, up_lo=130.0, up_hi=250.0, width=2, grid_check=False)
    serial = ignition_threshold(base, **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = ignition_threshold(base, executor=client.get_executor(), **kw)
    assert (dask.up_lo, dask.up_hi) == (serial.up_lo, serial.up_hi)
    assert [p["ignited"] for p in dask.probes] == [p["ignited"] for p in serial.probes]


def test_threshold_progress_and_settings_line(tmp_path, monkeypatch, capsys):
    """issue 22 items 3 and 5: a bar over the probes while it runs, and the result line
    names the grain grid, kinetics, criterion and Cv it used.  The probes are replaced
    by a stand-in that ignites above 150 m/s (the bisection and its reporting are what
    is tested here; the physics of the probes is tested above)."""
    from femhotspot.cli import main
    from femhotspot.studies import threshold as thr

    def probe(cfg, *args):
        up = cfg["wave"]["up"]
        return {"status": "ok", "summary": {"ignited": up > 150.0, "t_ignition": None,
                                            "T_peak": 1000.0}}

    monkeypatch.setattr(thr, "run_case", probe)
    assert main(["ignition-threshold", "--R0", "12.5e-6", "--kinetics", "rogers",
                 "--set", "hotspot.nr=8", "--rtol", "0.01", "--out",
                 str(tmp_path / "t")]) == 0
    out, err = capsys.readouterr()
    assert "probe" in err and "bracket [" in err
    line = [ln for ln in out.splitlines() if "threshold" in ln][-1]
    assert "threshold 15" in line
    # the grid check searched nr = 8 and 16 (the stand-in agrees on both: converged)
    for part in ("FEM P1 nr = 16", "rogers kinetics", "criterion local", "Cv constant",
                 "grids nr 8: 15", "nr 16: 15", "(converged to 1 %)", "mut 9.4e-12 s"):
        assert part in line, line


def test_below_the_steady_range_is_a_bound_not_a_band(tmp_path, monkeypatch, capsys):
    """issue 22 item 7, issue 19 item 3: a bed whose weakest plastic wave ignites has
    its threshold below the search's start just above u_y: threshold.csv gives that
    start as up_hi and no up_lo (not a bracket to the search's top), and the figure
    marks it (probes faked, as above)."""
    from femhotspot.cli import main
    from femhotspot.studies import threshold as thr
    from femhotspot.studies.threshold import START_FRACTION

    monkeypatch.setattr(thr, "run_case", lambda cfg, *a: {
        "status": "ok", "summary": {"ignited": True, "t_ignition": None, "T_peak": 1.0}})
    out = tmp_path / "t"
    assert main(["ignition-threshold", "--R0", "100e-6", "--quiet", "--out", str(out)]) == 0
    head, row = (out / "threshold.csv").read_text().splitlines()[:2]
    cells = dict(zip([h.split(" [")[0] for h in head.split(",")], row.split(",")))
    assert cells["up_lo"] == "" and cells["width"] == ""
    u_y, upmin = fh.yield_state(0.81).u, fh.single_wave_limit(0.81)
    start = u_y + START_FRACTION * (upmin - u_y)
    assert abs(float(cells["up_hi"]) - start) < 1e-9 and cells["below_steady_range"] == "True"
    assert 16.0 < start < 16.5
    assert (out / "threshold.png").stat().st_size > 1000


def test_a_given_lower_end_that_ignites_is_not_called_below_the_steady_range(
        tmp_path, monkeypatch, capsys):
    from femhotspot.cli import main
    from femhotspot.studies import threshold as thr

    monkeypatch.setattr(thr, "run_case", lambda cfg, *a: {
        "status": "ok", "summary": {"ignited": True, "t_ignition": None, "T_peak": 1.0}})
    assert main(["ignition-threshold", "--R0", "100e-6", "--up-min", "150", "--out",
                 str(tmp_path / "t")]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if "threshold" in ln][-1]
    assert "below the search's lower end 150 m/s" in line and "steady range" not in line


def test_sweep_of_reacting_pistons_draws_time_and_distance_to_ignition(tmp_path):
    """issue 19 item 4: a sweep over up of reacting piston cases writes a log-log figure
    of the time and run distance to ignition against piston speed, one line per grain
    size (rows stand in for the runs: the figure is what is tested)."""
    from femhotspot.plot import sweep_figures

    rows = []
    for R0 in (25e-6, 100e-6):
        for up, t in ((70.0, 9e-6), (100.0, 4e-6), (150.0, 2e-6), (40.0, None)):
            rows.append({"status": "ok", "up": up, "R0": R0, "wave_speed": 600.0 + up,
                         "T_peak": 900.0, "t_ignition": t if t else float("nan"),
                         "x_ignition": 0.7 * t * 748.0 if t else float("nan"),
                         "ignited": t is not None, "case": f"c{up}{R0}"})
    names = sweep_figures(rows, ["up", "R0"], tmp_path, units={"up": "m/s", "R0": "m"})
    assert "ignition_vs_up.png" in names
    assert (tmp_path / "ignition_vs_up.png").stat().st_size > 5000
    # the legend names grain radii in um, as the configuration's docs do
    from femhotspot.plot import _label

    assert _label(["R0", "phi0"], (1e-4, 0.81)) == "R0 = 100 um, phi0 = 0.81"


def test_grids_agree_only_when_the_brackets_allow_no_larger_difference():
    """issue 31 item 4: two 1 %-wide brackets whose upper ends are 0.4 % apart were
    called converged to 1 % although the thresholds in them may differ by 2.4 %."""
    from femhotspot.studies.threshold import grids_agree

    assert not grids_agree((150.0, 151.5), (151.1, 152.1), 0.01)    # 'converged' before
    assert grids_agree((151.0, 151.3), (151.2, 151.5), 0.01)
    assert not grids_agree((150.0, 150.3), (152.0, 152.3), 0.01)


def test_the_grid_check_narrows_its_brackets_and_does_not_pass_a_1p2_percent_change(
        monkeypatch):
    """A stand-in probe whose threshold moves 1.2 % from nr 8 to nr 16 and not after:
    the check goes on to nr 32 (brackets a quarter of grid_rtol wide) and says
    converged there."""
    from femhotspot.studies import threshold as thr

    at = {8: 150.0, 16: 151.8, 32: 151.8, 64: 151.8}

    def probe(cfg, *args):
        up, nr = cfg["wave"]["up"], cfg["hotspot"]["nr"]
        return {"status": "ok", "summary": {"ignited": up >= at[nr], "t_ignition": None,
                                            "T_peak": 1.0}}

    monkeypatch.setattr(thr, "run_case", probe)
    base = load_config(None, ["kinetics.preset=henson", "hotspot.nr=8"])
    res = thr.ignition_threshold(base, up_lo=100.0, up_hi=300.0, rtol=0.01, max_nr=64)
    assert [g["nr"] for g in res.grids] == [8, 16, 32] and res.converged
    assert all((g["up_hi"] - g["up_lo"]) <= 0.0025 * g["up_hi"] for g in res.grids)
    assert res.up_threshold == pytest.approx(151.8, rel=0.0025)


def test_the_threshold_progress_bar_keeps_its_total(monkeypatch):
    """issue 34 item 12: the bar's total counted the first grid's probes only, so the
    grid check ran it past 100 %.  Now each grid's stage extends it, the count never
    passes it, and a finished search ends at its total."""
    import tqdm as tqdm_module

    from femhotspot.studies import threshold as thr

    at = {8: 150.0, 16: 151.8, 32: 151.8, 64: 151.8}
    monkeypatch.setattr(thr, "run_case", lambda cfg, *a: {
        "status": "ok", "summary": {"ignited": cfg["wave"]["up"] >= at[cfg["hotspot"]["nr"]],
                                    "t_ignition": None, "T_peak": 1.0}})
    seen = []

    class Bar:
        def __init__(self, total, **kw):
            self.total, self.n = total, 0

        def update(self, k):
            self.n += k
            seen.append((self.n, self.total))

        def set_description_str(self, *a):
            pass

        refresh = set_description_str

        def close(self):
            seen.append(("closed", self.n, self.total))

    monkeypatch.setattr(tqdm_module, "tqdm", Bar)
    base = load_config(None, ["kinetics.preset=henson", "hotspot.nr=8"])
    res = thr.ignition_threshold(base, up_lo=100.0, up_hi=300.0, rtol=0.01, max_nr=64,
                                 progress=True)
    assert [g["nr"] for g in res.grids] == [8, 16, 32]
    assert all(n <= total for n, total in seen[:-1])
    assert seen[-1] == ("closed", len(res.probes), len(res.probes))


@pytest.mark.parametrize("kw, match", [
    (dict(rtol="0.1"), "rtol must be a number"),                                # TH07
    (dict(width=0), r"width = 0 is out of range"),                              # TH08
    (dict(width=-5), r"width = -5 is out of range"),                            # TH09
    (dict(max_rounds=-1), r"max_rounds = -1 is out of range"),                  # TH10
    (dict(rtol=10.0), r"rtol = 10.0 is out of range"),                          # TH11
    (dict(rtol=2.0), r"rtol = 2.0 is out of range"),                            # IT21
    (dict(max_nr=-1, grid_check=True), r"max_nr = -1 is out of range"),         # TT06
])
def test_threshold_loop_settings_are_checked_before_any_probe(kw, match, monkeypatch):
    from femhotspot.studies import threshold as thr

    monkeypatch.setattr(thr, "run_case", lambda *a: pytest.fail("a probe ran"))
    base = load_config(None, ["kinetics.preset=henson", "hotspot.nr=20"])
    args = dict(up_hi=300.0, rtol=0.5, grid_check=False)
    args.update(kw)
    with pytest.raises(InputError, match=match):
        thr.ignition_threshold(base, **args)
    with pytest.raises(InputError, match="base must be a RunConfig"):          # TH14
        thr.ignition_threshold({"kinetics": {"preset": "henson"}}, up_hi=300.0)


def test_a_bracket_short_of_rtol_after_max_rounds_is_noted(monkeypatch):
    """TT10: rtol 1e-300 ended on the round cap with no word."""
    from femhotspot.studies import threshold as thr

    monkeypatch.setattr(thr, "run_case", lambda cfg, *a: {
        "status": "ok", "summary": {"ignited": cfg["wave"]["up"] > 150.0,
                                    "t_ignition": None, "T_peak": 1.0}})
    base = load_config(None, ["kinetics.preset=henson", "hotspot.nr=8"])
    res = thr.ignition_threshold(base, up_lo=100.0, up_hi=300.0, rtol=1e-12,
                                 max_rounds=3, grid_check=False)
    assert res.notes and "after max_rounds = 3 rounds" in res.notes[0]


def test_a_reacting_steady_sweep_draws_its_time_to_ignition(tmp_path, monkeypatch):
    """issue 34 item 4: a reacting steady sweep had no time-to-ignition figure and did
    not mark the cases that did not ignite.  Rows stand in for the runs (the figure is
    what is tested): the ignited ones are on two lines (from the 1 % point, from the
    head), the others triangles along the top."""
    from femhotspot import plot

    figs = {}
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.__setitem__(
        path.name, fig))
    rows = []
    for up, t in ((80.0, None), (120.0, 4e-6), (200.0, 1e-6), (400.0, 2e-7)):
        rows.append({"status": "ok", "case": f"c{up}", "up": up, "D": 600.0 + up,
                     "phi_end": 0.95, "Ps_end": 1e9, "rhos_end": 1950.0,
                     "zone_length": 1e-3, "S_compaction_max": 1e9,
                     "plastic_strain_end": 0.1, "liquid_fraction_max": 0.0,
                     "T_peak": 900.0, "T_bulk_end": 320.0, "ignited": t is not None,
                     "ignition_criterion": "local",
                     "t_ignition": t if t else float("nan"),
                     "t_ignition_from_head": 1.5 * t if t else float("nan")})
    names = plot.sweep_figures(rows, ["up"], tmp_path, units={"up": "m/s"})
    assert "ignition_vs_up.png" in names
    a = figs["ignition_vs_up.png"].axes[0]
    lines = {ln.get_label(): ln for ln in a.lines}
    assert list(lines["from the 1 % point"].get_xdata()) == [120.0, 200.0, 400.0]
    assert list(lines["from the head"].get_ydata()) == pytest.approx([6.0, 1.5, 0.3])
    assert list(lines["not ignited"].get_xdata()) == [80.0]
    assert "time to ignition" in a.get_ylabel() and "local" in a.get_title()
