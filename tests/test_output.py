"""What users touch: the run command, its files (meshio and ParaView), config, bad input."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

import femhotspot as fh
from femhotspot.cli import main
from femhotspot.config import RunConfig, apply_overrides
from femhotspot.io import VTU_BULK_ARRAYS, VTU_GRAIN_ARRAYS

# its module-scoped fixtures are costly: one worker runs the whole file
pytestmark = pytest.mark.xdist_group("test_output")

PVPYTHON = shutil.which("pvpython")
REQUIRE_PV = os.environ.get("FEMHOTSPOT_REQUIRE_PARAVIEW") == "1"
PV_SCRIPT = Path(__file__).with_name("pv_check.py")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """The main job exactly as README runs it (defaults: D = 748.2 m/s, FE P1, melting)."""
    base = tmp_path_factory.mktemp("run")
    out = base / "femhotspot-run"
    r = subprocess.run([sys.executable, "-m", "femhotspot.cli", "run", "--quiet"], cwd=base,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "" and r.stderr == ""
    return out


def test_run_writes_every_file(run_dir):
    for name in ("summary.json", "config.toml", "result.npz", "bulk.csv", "bulk.vtu",
                 "grain.vtu", "grain_series.pvd", "bulk.png", "heating.png", "radii.png",
                 "grain_temperature.png", "melting.png"):
        assert (run_dir / name).stat().st_size > 0, name
    assert not list(run_dir.parent.glob(".*partial"))      # no temporary leftovers
    s = json.loads((run_dir / "summary.json").read_text())["summary"]
    assert s["D"] == 748.2 and s["grain_model"] == "fem" and s["element"] == "P1"
    # the command is the library call: the same peak to the bit
    assert s["T_peak"] == fh.solve_wave(D=748.2, grain="fem").summary()["T_peak"]
    assert s["energy_error_max"] < 1e-8


def test_bulk_csv(run_dir):
    lines = (run_dir / "bulk.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[0] == "xi [m]" and "T_bulk [K]" in head and "S_compaction [W/m3]" in head
    data = np.loadtxt(run_dir / "bulk.csv", delimiter=",", skiprows=1)
    res = fh.WaveResult.load(run_dir / "result.npz")
    assert data.shape == (res.xi.size, len(head))
    assert np.allclose(data[:, head.index("T_bulk [K]")], res.T_bulk, rtol=1e-9)


def test_vtu_read_back_with_meshio(run_dir):
    res = fh.WaveResult.load(run_dir / "result.npz")
    b = meshio.read(run_dir / "bulk.vtu")
    assert b.points.shape == (res.xi.size, 3)
    assert np.array_equal(b.points[:, 0], res.xi)
    assert set(VTU_BULK_ARRAYS) <= set(b.point_data)
    for name in VTU_BULK_ARRAYS:
        assert np.array_equal(b.point_data[name], getattr(res, name)), name
    g = meshio.read(run_dir / "grain.vtu")
    nx, nr = res.T.shape
    assert g.points.shape == (nx * nr, 3) and g.cells_dict["quad"].shape == ((nx - 1) * (nr - 1), 4)
    assert set(VTU_GRAIN_ARRAYS) <= set(g.point_data)
    assert np.array_equal(g.point_data["T"].reshape(nx, nr), res.T)
    # y is the radius stretched to half the xi extent (a 2:1 plot, not 1364:1); the
    # factor is field data and the true radius a point array
    ys = float(g.field_data["y_scale"][0])
    assert ys > 100.0
    assert np.allclose(g.points[:, 1], ys * g.point_data["r"], rtol=1e-15, atol=0)
    assert g.point_data["r"].max() == res.grain_r[-1]    # metres
    width = np.ptp(g.points[:, 0])
    assert np.ptp(g.points[:, 1]) == pytest.approx(0.5 * width, rel=1e-12)
    lam = g.point_data["liquid_fraction"]
    assert 0.0 <= lam.min() <= lam.max() <= 1.0
    prof = meshio.read(run_dir / "grain_series" / "profile_00000.vtu")
    assert np.array_equal(prof.point_data["T"], res.T[0])
    # each profile names its station and time (VTK field data, which meshio's writer
    # alone would drop)
    last = meshio.read(run_dir / "grain_series" / f"profile_{nx - 1:05d}.vtu")
    assert float(last.field_data["xi"][0]) == res.grain_xi[-1]
    assert float(last.field_data["t"][0]) > 0.0


def _pv(folder: Path, cwd: Path) -> dict:
    r = subprocess.run([PVPYTHON, str(PV_SCRIPT), str(folder)], cwd=cwd,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.paraview
def test_paraview_opens_every_file_from_another_folder(run_dir, tmp_path):
    if PVPYTHON is None:
        if REQUIRE_PV:
            pytest.fail("pvpython is required (FEMHOTSPOT_REQUIRE_PARAVIEW=1): "
                        "apt-get install python3-paraview")
        pytest.skip("pvpython not installed (Debian: apt-get install python3-paraview)")
    res = fh.WaveResult.load(run_dir / "result.npz")
    # move the whole folder away and open it from yet another folder
    moved = tmp_path / "moved" / "results"
    shutil.copytree(run_dir, moved)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = _pv(moved, elsewhere)
    b, g, s = out["bulk"], out["grain"], out["series"]
    assert b["points"] == res.xi.size and b["cells"] == res.xi.size - 1
    assert set(VTU_BULK_ARRAYS) <= set(b["arrays"])
    assert np.isclose(b["arrays"]["T_bulk"][1], res.T_bulk.max())
    assert np.isclose(b["arrays"]["phi"][1], res.phi[-1])
    nx, nr = res.T.shape
    assert g["points"] == nx * nr and g["cells"] == (nx - 1) * (nr - 1) and g["celltype"] == 9
    assert np.isclose(g["arrays"]["T"][1], res.summary()["T_peak"])
    assert g["arrays"]["liquid_fraction"] == [0.0, 1.0]
    assert s["n"] == nx and s["points"] == nr
    assert np.isclose(s["t1"], res.t[-1], rtol=1e-9) and s["t0"] == 0.0
    assert np.isclose(s["arrays"]["T"][1], res.T[-1].max())


def test_run_config_reproduces_summary(run_dir, tmp_path):
    out = tmp_path / "again"
    assert main(["run", "--config", str(run_dir / "config.toml"), "--out", str(out),
                 "--quiet", "--no-figures"]) == 0
    a = json.loads((run_dir / "summary.json").read_text())["summary"]
    b = json.loads((out / "summary.json").read_text())["summary"]
    assert a == b
    assert (out / "config.toml").read_text() == (run_dir / "config.toml").read_text()


def test_result_npz_round_trip(run_dir, tmp_path):
    res = fh.WaveResult.load(run_dir / "result.npz")
    res.save(tmp_path / "copy.npz")
    back = fh.WaveResult.load(tmp_path / "copy.npz")
    for f in ("xi", "phi", "T", "H", "liquid_fraction", "march_energy_error"):
        assert np.array_equal(getattr(back, f), getattr(res, f))
    assert back.summary() == res.summary() and back.config == res.config


def test_export_re_exports(run_dir, tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["export", str(run_dir / "result.npz"), "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["T_peak"] > 900
    assert (out / "bulk.csv").read_text() == (run_dir / "bulk.csv").read_text()
    assert (out / "grain_series.pvd").read_text() == (run_dir / "grain_series.pvd").read_text()
    assert (out / "melting.png").exists()


def test_json_and_supersonic_run(tmp_path, capsys):
    out = tmp_path / "ss"
    assert main(["run", "--D", "3500", "--set", "hotspot.nr=30", "--out", str(out),
                 "--json", "--no-figures"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["supersonic"] and s["nr"] == 30 and s["T_peak"] > 2500
    assert s["units"]["T_peak"] == "K" and s["units"]["D"] == "m/s"


def test_pdf_on_request(tmp_path):
    out = tmp_path / "pdf"
    assert main(["run", "--D", "3500", "--set", "hotspot.model='none'", "--out", str(out),
                 "--quiet", "--pdf"]) == 0
    assert (out / "bulk.pdf").read_bytes()[:4] == b"%PDF"
    assert not (out / "grain.vtu").exists()


# ----------------------------------------------------------------- bad input
def _cli(args, cwd):
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", *args], cwd=cwd,
                          capture_output=True, text=True)


@pytest.mark.parametrize("args,match", [
    (["--set", "hotspot.nrr=50"], "hotspot.nr"),
    (["--set", "grain.Y=-1"], "grain.Y"),
    (["--set", "hotspot.nr=1"], "hotspot.nr"),
    (["--phi0", "0.5"], "phi0"),
    (["--D", "-3"], "D"),
    (["--up", "90"], "106.07"),
    (["--set", "nonsense"], "section.key=value"),
    (["--config", "missing.toml"], "does not exist"),
])
def test_bad_input_refused_before_anything_is_written(tmp_path, args, match):
    r = _cli(["run", *args, "--out", "out"], tmp_path)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and match in r.stderr
    assert "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_existing_folder_needs_force(tmp_path):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "mine.txt").write_text("earlier results")
    r = _cli(["run", "--out", str(out), "--quiet"], tmp_path)
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "mine.txt").read_text() == "earlier results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep"]
    r = _cli(["run", "--out", str(out), "--quiet", "--force", "--no-figures",
              "--set", "hotspot.model='none'"], tmp_path)
    assert r.returncode == 0 and not (out / "mine.txt").exists()
    assert (out / "summary.json").exists()


def test_unwritable_folder(tmp_path):
    for target in ("/proc/femhotspot-out", str(tmp_path / "a_file" / "out")):
        (tmp_path / "a_file").write_text("x")
        r = _cli(["run", "--out", target, "--quiet"], tmp_path)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
        assert "Traceback" not in r.stderr


def test_numerical_failure_exit_3(monkeypatch, tmp_path, capsys):
    import importlib

    solve_mod = importlib.import_module("femhotspot.solve")

    def fail(*a, **k):
        raise fh.IntegrationError("bulk integration failed near xi = -1e-3 m: test",
                                  xi=-1e-3, message="test")

    monkeypatch.setattr(solve_mod, "integrate_bulk", fail)
    assert main(["run", "--out", str(tmp_path / "x"), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "xi = -1e-3 m" in err
    assert not (tmp_path / "x").exists()


def test_every_summary_key_has_a_unit(run_dir):
    from femhotspot.steady.result import SUMMARY_UNITS

    data = json.loads((run_dir / "summary.json").read_text())
    assert set(data["units"]) == set(data["summary"])
    assert set(data["summary"]) <= set(SUMMARY_UNITS)
    assert data["units"]["T_peak"] == "K" and data["units"]["zone_length"] == "m"


def test_sweep_axes_and_csv_headers_carry_units():
    from femhotspot.studies.sweep import axis_unit

    assert axis_unit("up") == "m/s" and axis_unit("R0") == "m"
    assert axis_unit("compaction.muc") == "kg/(m s)" and axis_unit("solid.c0") == "m/s"
    assert axis_unit("piston.burn_rate") == "m/s" and axis_unit("piston.t_end") == "s"
    assert axis_unit("omega") == "-"


def test_grain_field_figure_resamples_fine_grids(monkeypatch, tmp_path):
    """A grid finer than the figure has rows is drawn on FIGURE_ROWS uniform radii
    (Gouraud shading of every node of a 1500-node grid took 11 s of a 15 s run); the
    resampled field is the nodal field's linear interpolant."""
    import matplotlib

    matplotlib.use("Agg")
    from femhotspot import plot

    r = fh.solve_wave(D=3500.0, grain="fem", nr=30, n_store=12)
    monkeypatch.setattr(plot.wave, "FIGURE_ROWS", 16)
    plt = plot._plt()
    fig, a = plt.subplots()
    plot._grain_panel(a, r, fig)
    mesh = a.collections[0]
    shown = np.asarray(mesh.get_array()).reshape(16, -1)        # (radii, xi stations)
    fine = np.linspace(r.grain_r[0], r.grain_r[-1], 16)
    expect = np.array([np.interp(fine, r.grain_r, row) for row in r.T]).T
    assert shown.shape == (16, r.grain_xi.size)
    np.testing.assert_allclose(shown, expect, rtol=1e-12)
    plt.close(fig)


def test_results_print_one_screen():
    """repr of a result is a summary, not its arrays (issue 22 item 9)."""
    w = fh.solve_wave(D=748.2, grain="fem", nr=20)
    text = repr(w)
    assert len(text.splitlines()) <= 6 and len(text) < 800 and "array" not in text
    assert "D = 748.2000 m/s" in text and f"T_peak {w.summary()['T_peak']:.2f} K" in text
    p = fh.solve_piston(300.0, 2e-7, ncells=100, length=1e-3, grain="fem", nr=8)
    text = repr(p)
    assert len(text.splitlines()) <= 6 and "array" not in text and "T_peak" in text
    assert "hot spots" not in repr(fh.solve_piston(300.0, 2e-7, ncells=100, length=1e-3))


def test_labelled_arrays_and_tables(tmp_path):
    """issue 22 item 10: xarray datasets (units in attributes) that survive netCDF, a
    pandas table of a sweep, and piston.nc from the CLI."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("pandas")
    from femhotspot.files import write_netcdf
    from femhotspot.studies.sweep import sweep

    w = fh.solve_wave(up=300.0, grain="fem", nr=12)
    ds = w.to_xarray()
    ds.to_netcdf(tmp_path / "w.nc", engine="scipy")
    back = xr.open_dataset(tmp_path / "w.nc", engine="scipy")
    assert np.array_equal(back["T"].values, w.T) and back["T"].attrs["units"] == "K"
    assert np.array_equal(back["xi"].values, w.xi) and back["Ps"].attrs["units"] == "Pa"
    # the summary's numbers are 0-d variables carrying their units (issue 34 item 10:
    # ~80 global attributes units_<key> stood beside bare numbers); words stay attributes
    assert back["T_peak"].ndim == 0 and float(back["T_peak"]) == w.summary()["T_peak"]
    assert back["T_peak"].attrs["units"] == "K" and back["D"].attrs["units"] == "m/s"
    assert not [k for k in back.attrs if k.startswith("units_")]
    assert back.attrs["grain_model"] == w.summary()["grain_model"]
    # dimensionless as CF / UDUNITS and pint-xarray spell it (issue 34 item 10)
    assert back["phi"].attrs["units"] == "1" and back["phi_end"].attrs["units"] == "1"
    assert "[solid]" in back.attrs["config_toml"]
    back.close()
    # NetCDF-4 (HDF5, compressed) where h5netcdf is installed, NetCDF-3 otherwise
    assert write_netcdf(ds, tmp_path / "w4.nc") == "NETCDF4"
    assert (tmp_path / "w4.nc").read_bytes()[:4] == b"\x89HDF"
    with xr.open_dataset(tmp_path / "w4.nc") as b4:
        assert np.array_equal(b4["T"].values, w.T) and b4["T_peak"].attrs["units"] == "K"
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]
    df = sweep({"up": [200.0, 300.0]}, apply_overrides(RunConfig(), ["hotspot.nr=8"])
               ).to_pandas()
    assert list(df["up"]) == [200.0, 300.0] and df.attrs["units"]["T_peak"] == "K"
    out = tmp_path / "p"
    assert main(["piston", "--up", "300", "--t-end", "2e-7", "--length", "1e-3",
                 "--ncells", "80", "--netcdf", "--quiet", "--out", str(out)]) == 0
    with xr.open_dataset(out / "piston.nc") as p:
        assert p["phi"].dims == ("t", "m") and p["Ps"].attrs["units"] == "Pa"
        assert p["phi"].attrs["units"] == "1"
        assert p.sizes["m"] == 80
        assert p["wave_speed"].attrs["units"] == "m/s" and p["mut"].attrs["units"] == "s"


def test_netcdf_falls_back_to_netcdf3_without_h5netcdf(tmp_path, monkeypatch):
    """Without h5netcdf the same dataset is written as NetCDF-3 through SciPy."""
    import builtins

    xr = pytest.importorskip("xarray")
    from femhotspot.files import write_netcdf

    real = builtins.__import__

    def no_h5(name, *a, **kw):
        if name in ("h5netcdf", "h5py"):
            raise ImportError(name)
        return real(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_h5)
    ds = fh.solve_piston(300.0, 2e-7, ncells=80, length=1e-3).to_xarray()
    assert write_netcdf(ds, tmp_path / "p.nc") == "NETCDF3_64BIT"
    monkeypatch.setattr(builtins, "__import__", real)
    assert (tmp_path / "p.nc").read_bytes()[:4] == b"CDF\x02"
    with xr.open_dataset(tmp_path / "p.nc", engine="scipy") as back:
        assert back["wave_speed"].ndim == 0 and back["wave_speed"].attrs["units"] == "m/s"


def test_sweep_figures_scale_their_axes(tmp_path, monkeypatch):
    """issue 22 item 7: an omega axis spanning decades is logarithmic, and a bed's
    end pressure below 1 GPa is in MPa."""
    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    rows = [{"status": "ok", "case": f"c{k}", "omega": om, "up": 60.0, "D": 555.0,
             "phi_end": 0.9, "Ps_end": 6.1e7, "rhos_end": 1907.0, "zone_length": 1e-2,
             "S_compaction_max": 1e9, "plastic_strain_end": 0.1,
             "liquid_fraction_max": 0.0, "T_peak": 500.0, "T_bulk_end": 302.0}
            for k, om in enumerate((1.0, 100.0, 1e4))]
    plot.sweep_figures(rows, ["omega"], tmp_path)
    bulk = figs[0].axes
    assert all(a.get_xscale() == "log" for a in bulk if a.get_visible() and a.lines)
    assert any("MPa" in a.get_ylabel() for a in bulk)


def test_piston_diagrams_name_the_speed_and_draw_the_steady_fronts(tmp_path, monkeypatch):
    """issue 22 item 7: x-t diagrams name the piston speed, overlay the steady fronts of
    a constant piston (precursor and plastic wave at 60 m/s), keep temperatures off the
    start-up spike's scale and give a 60 m/s bed's pressures in MPa."""
    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    r = fh.solve_piston(60.0, 2e-7, ncells=60, length=6e-4, omega_speed=748.2)
    plot.piston_figures(r, tmp_path, material=fh.HMX)
    titles = [f.axes[0].get_title() for f in figs]
    assert all("up = 60 m/s" in t for t in titles), titles
    labels = [ln.get_label() for ln in figs[0].axes[0].lines]
    assert any("precursor" in lab and "748.2" in lab for lab in labels), labels
    assert any("plastic wave 554.9" in lab for lab in labels), labels
    assert "MPa" in figs[1].axes[1].get_ylabel()                 # the Ps colour bar
    mesh = figs[2].axes[0].collections[0]                        # T_bulk
    assert mesh.norm.vmax < float(np.max(r.T_bulk))


def test_piston_diagrams_draw_the_cells_between_their_corners(tmp_path, monkeypatch):
    """The x-t diagrams draw each cell of each snapshot as a quad between corners
    computed from the Lagrangian positions (the piston face at the left, midway between
    the cells' centres, midway between the snapshots), not guessed by matplotlib from
    the centres: no warning that the edges may be wrong where parcels are at rest
    between snapshots (ahead of the wave), every row of corners increasing in x, every
    cell's centre inside its quad's x-range at its snapshot, and the first row's left
    corner the piston face."""
    import warnings

    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    r = fh.solve_piston(60.0, 2e-7, ncells=60, length=6e-4, omega_speed=748.2)
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*pcolormesh.*")
        plot.piston_figures(r, tmp_path, material=fh.HMX)
    corners = figs[0].axes[0].collections[0].get_coordinates()
    nt, n = r.x.shape
    assert corners.shape == (nt + 1, n + 1, 2)
    X = corners[..., 0] * 1e-3
    assert np.all(np.diff(X, axis=1) > 0.0)
    # snapshot k's cells lie between the corner rows around it (times k-1/2, k+1/2)
    lo = np.minimum(X[:-1, :-1], X[1:, :-1])
    hi = np.maximum(X[:-1, 1:], X[1:, 1:])
    assert np.all((lo <= r.x * (1 + 1e-12)) & (r.x <= hi * (1 + 1e-12)))
    assert X[0, 0] == pytest.approx(r.x[0, 0] - 0.5 * (r.x[0, 1] - r.x[0, 0]), abs=1e-15)
    T = corners[..., 1] * 1e-6
    assert T[0, 0] == 0.0 and T[-1, 0] == pytest.approx(r.t[-1])


def test_piston_diagrams_mark_ignition_and_the_piston(tmp_path, monkeypatch):
    """issue 34 items 8-9: the x-t diagrams mark every parcel's ignition and the first
    developed one (the summary's t_ignition, at its parcel's position then), draw the
    path of the parcel at start_length, paint an ignited parcel grey after its ignition
    in the grain diagram (its reaction is off: it would seem to quench), end the
    pressure scale below the start-up spike, and label the piston region."""
    import warnings

    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # the first step's pace
        r = fh.solve_piston(500.0, 0.5e-6, kinetics="henson", grain="fem", nr=8,
                            length=1.5e-3, ncells=300, snapshots=30)
    s = r.summary()
    assert s["ignited"]
    plot.piston_figures(r, tmp_path, material=fh.HMX)
    names = ["phi", "Ps", "T_bulk", "T_grain"]
    for fig, name in zip(figs, names):
        ax = fig.axes[0]
        assert "piston" in [t.get_text() for t in ax.texts], name
        assert "from impact" in ax.get_ylabel() and "piston's start" in ax.get_xlabel()
        labels = {ln.get_label(): ln for ln in ax.lines}
        star = [ln for lab, ln in labels.items() if lab.startswith("first developed")]
        assert len(star) == 1, name
        xs, ts = (float(v[0]) for v in star[0].get_data())
        assert ts == pytest.approx(1e6 * s["t_ignition"], rel=1e-12)
        i = int(np.argmin(np.abs(r.m - s["m_ignition"])))
        assert xs == pytest.approx(1e3 * np.interp(s["t_ignition"], r.t, r.x[:, i]))
        dots = [ln for lab, ln in labels.items() if lab.startswith("a parcel ignites")]
        assert len(dots[0].get_xdata()) == int(np.isfinite(r.t_ignition).sum())
        assert any(lab.startswith("parcel from start_length") for lab in labels)
    # the pressure's colour scale ends below the start-up spike at the piston face
    ps = figs[1].axes[0].collections[0]
    assert ps.norm.vmax < 1e-9 * float(np.max(r.Ps))
    # after its ignition a parcel's cells are masked (drawn grey), before it they are not
    grain = [c for c in figs[3].axes[0].collections if hasattr(c, "get_array")
             and c.get_array() is not None and np.ndim(c.get_array()) >= 1][0]
    mask = np.ma.getmaskarray(grain.get_array()).reshape(r.x.shape)
    lit = np.isfinite(r.t_ignition)
    after = r.t[:, None] > np.where(lit, r.t_ignition, np.inf)[None, :]
    assert after.any() and np.array_equal(mask, after)
    assert "not drawn" in " ".join(t.get_text() for t in
                                   figs[3].axes[0].get_legend().get_texts())


def test_supersonic_bulk_figure_draws_the_shock(tmp_path, monkeypatch):
    """issue 22 item 7: a supersonic wave's bulk figure draws the ambient bed ahead of
    the head and the jump at it (from the ambient state to the post-shock head)."""
    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    r = fh.solve_wave(up=900.0)
    assert r.supersonic
    plot.bulk_figure(r, tmp_path / "b.png")
    ax_ps = figs[0].axes[1]
    # the head (the shock) where the figures' origin, the 1 % point, puts it
    h = -1e3 * r.xi_reference
    assert 0.0 <= h < 0.01 * (-1e3 * r.xi[-1])     # a hair ahead of the 1 % point (0.5 %)
    jumps = [ln for ln in ax_ps.lines if list(ln.get_xdata()) == [h, h]]
    assert len(jumps) == 1
    lo, hi = sorted(jumps[0].get_ydata())
    assert lo == 0.0 and hi == pytest.approx(r.Ps[0] * 1e-6, rel=1e-12)
    ax_rho = figs[0].axes[2]
    ahead = [ln for ln in ax_rho.lines if min(ln.get_xdata()) >= h and
             max(ln.get_xdata()) > h]
    # mass through the shock: phi rhos (D - u) is the ambient phi0 rhos0 D
    assert ahead[0].get_ydata()[0] == pytest.approx(fh.HMX.solid.rhos0, rel=1e-6)
    subsonic = fh.solve_wave(up=200.0)
    plot.bulk_figure(subsonic, tmp_path / "s.png")
    assert not [ln for ln in figs[1].axes[1].lines if len(set(ln.get_xdata())) == 1]


def test_figure_panels_do_not_overlap(tmp_path):
    """issue 22 item 7: the y-label of a panel stays clear of its left neighbour (the
    layout pass in save_figure)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from femhotspot import plot

    fig, ax = plt.subplots(2, 3, figsize=(13, 7))
    for a in ax.ravel():
        a.plot([0, 1e5], [0, 1e5])
        a.set_ylabel("a long label with units [kg/m$^3$]")
    plot.save_figure(fig, tmp_path / "f.png")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    for row in ax:
        for left, right in zip(row[:-1], row[1:]):
            lab = right.yaxis.label.get_window_extent(r)
            ticks = left.get_tightbbox(r)
            assert lab.x0 > ticks.x1 - 1.0


def test_steady_and_piston_results_share_one_file_format(tmp_path):
    """WaveResult and PistonResult write and read through one pair of functions
    (femhotspot.files.save_result_npz / read_result_npz): a round trip is lossless, and
    a file of the other kind is refused with what it holds."""
    p = fh.solve_piston(500.0, t_end=2e-8, length=2e-4, snapshots=2)
    p.save(tmp_path / "piston.npz")
    back = fh.PistonResult.load(tmp_path / "piston.npz")
    assert np.array_equal(back.phi, p.phi) and back.info == p.info
    w = fh.solve_wave(D=748.2)
    w.save(tmp_path / "wave.npz")
    assert np.array_equal(fh.WaveResult.load(tmp_path / "wave.npz").phi, w.phi)
    with pytest.raises(fh.InputError, match=r"is not a femhotspot.WaveResult file \(it holds "
                                         r"a femhotspot.PistonResult\)"):
        fh.WaveResult.load(tmp_path / "piston.npz")
    with pytest.raises(fh.InputError, match=r"is not a femhotspot.PistonResult file"):
        fh.PistonResult.load(tmp_path / "wave.npz")
    with pytest.raises(fh.InputError, match="does not exist"):
        fh.PistonResult.load(tmp_path / "missing.npz")


def test_figures_measure_from_the_same_origin_as_the_printed_numbers(tmp_path,
                                                                   monkeypatch):
    """issue 34 item 2: printed numbers and summary.json measure from the wave's 1 %
    point, the figures measured from the head (at 60 m/s T_peak printed at -5.52 mm,
    its arrow near -16.5 mm; ignition.png titled 2.21 us, its runaway near 3.2 us on its
    own axis).  Every wave figure now puts its origin at the reference point."""
    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    w = fh.solve_wave(up=60.0, omega_speed=fh.minimum_wave_speed(0.81), grain="fem",
                      nr=12)
    s = w.summary()
    plot.grain_field_figure(w, tmp_path / "g.png")
    (ax,) = [a for a in figs[-1].axes if a.get_xlabel()]
    assert "1 % point" in ax.get_xlabel()
    peak = [t for t in ax.texts if t.get_text().startswith("peak")][0]
    assert peak.xy[0] == pytest.approx(1e3 * s["xi_T_peak"], rel=1e-9)
    plot.bulk_figure(w, tmp_path / "b.png")
    assert all("1 % point" in a.get_xlabel() for a in figs[-1].axes[-2:])
    r = fh.solve_wave(up=400.0, grain="fem", nr=12, kinetics="henson")
    si = r.summary()
    assert si["ignited"]
    plot.ignition_figure(r, tmp_path / "i.png")
    a = figs[-1].axes[0]
    assert a.get_xlabel() == plot.T_LABEL and f"{1e6 * si['t_ignition']:.4g} us" in \
        a.get_title()
    # the criterion is met on this axis at the title's time: the largest reacted
    # fraction crosses 0.5 at the first stored station past it (0.1785 us against
    # 0.1782 us; the head origin put it 0.148 us later)
    t, lam = (np.asarray(v) for v in figs[-1].axes[2].lines[0].get_data())  # twin of a
    cross = t[np.argmax(lam >= 0.5)]
    assert cross == pytest.approx(1e6 * si["t_ignition"], rel=0.01)


@pytest.fixture
def captured(monkeypatch):
    """``(plot, figs)``: the plot module with save_figure capturing the figures, which
    are closed afterwards."""
    import matplotlib.pyplot as plt

    from femhotspot import plot

    figs = []
    monkeypatch.setattr(plot._common, "save_figure", lambda fig, path: figs.append(fig))
    yield plot, figs
    for f in figs:
        plt.close(f)


def _inside(fig, artist, ax) -> bool:
    """Whether ``artist``'s drawn box overlaps the axes' plotting area."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    a, b = artist.get_window_extent(r), ax.get_window_extent(r)
    return a.x0 < b.x1 and a.x1 > b.x0 and a.y0 < b.y1 and a.y1 > b.y0


def test_sweep_figures_give_grain_sizes_in_um_and_legends_their_units(tmp_path,
                                                                     captured):
    """issue 34 item 9: an R0 axis was in metres (0.00010 ticks running together) and
    the legends said 'up = 60' without a unit."""
    plot, figs = captured
    rows = [{"status": "ok", "case": f"c{k}", "up": up, "R0": R0, "D": 555.0 + up,
             "phi_end": 0.9, "Ps_end": 6.1e7, "rhos_end": 1907.0, "zone_length": 1e-2,
             "S_compaction_max": 1e9, "plastic_strain_end": 0.1,
             "liquid_fraction_max": 0.0, "T_peak": 500.0 + 1e6 * R0, "T_bulk_end": 302.0}
            for k, (up, R0) in enumerate((u, R) for u in (150.0, 200.0)
                                         for R in (50e-6, 100e-6, 200e-6))]
    plot.sweep_figures(rows, ["up", "R0"], tmp_path, units={"up": "m/s", "R0": "m"})
    by_title = {f._suptitle.get_text(): f for f in figs}
    vs_r0 = by_title["bulk model against grain radius R0 (Figures 4.14, 4.16)"]
    a = vs_r0.axes[0]
    assert a.get_xlabel() == "grain radius R0 [um]"
    assert sorted(a.lines[0].get_xdata()) == pytest.approx([50.0, 100.0, 200.0])
    assert [t.get_text() for t in a.get_legend().get_texts()] == ["up = 150 m/s",
                                                                  "up = 200 m/s"]
    vs_up = by_title["bulk model against piston speed up (Figures 4.14, 4.16)"]
    assert vs_up.axes[0].get_xlabel() == "piston speed up [m/s]"
    assert "R0 = 50 um" in [t.get_text() for t in vs_up.axes[0].get_legend().get_texts()]


def test_wave_figures_keep_their_labels_off_the_curves(tmp_path, captured):
    """issue 34 item 9: the two-wave radii.png's label box hid 10 mm of the grain
    radius, the heating legend sat on the curves and named one '(listing)'."""
    plot, figs = captured
    w = fh.solve_wave(up=60.0, omega_speed=fh.minimum_wave_speed(0.81))
    plot.radii_figure(w, tmp_path / "r.png")
    plot.heating_figure(w, tmp_path / "h.png")
    for fig in figs:
        ax = fig.axes[0]
        assert not ax.texts                       # no label box in the plotting area
        legend = ax.get_legend()
        texts = [t.get_text() for t in legend.get_texts()]
        assert plot.YIELD_LABEL in texts          # the yield state is named there
        assert not _inside(fig, legend, ax)
        assert not any("listing" in t for t in texts)


def test_threshold_figure_does_not_join_radii_and_gives_diameters(tmp_path, captured):
    """issue 34 item 9: threshold.png joined two radii by a line (an interpolation the
    bisection never made)."""
    from types import SimpleNamespace as NS

    plot, figs = captured
    rows = [NS(phi0=0.81, R0=R, up_threshold=u, up_lo=u - 1, up_hi=u + 1,
               below_steady_range=False) for R, u in ((25e-6, 108.8), (100e-6, 72.0))]
    plot.threshold_figure(rows, tmp_path / "t.png")
    ax = figs[0].axes[0]
    joined = [ln for ln in ax.lines if len(ln.get_xdata()) > 1
              and ln.get_linestyle() not in ("None", "", " ")
              and len(set(np.round(ln.get_ydata(), 9))) > 1]
    assert not joined
    tops = [c for c in ax.child_axes if "diameter" in c.get_xlabel()]
    assert len(tops) == 1


def test_calibration_figure_has_units_residuals_and_says_what_its_bars_are(
        tmp_path, captured):
    """issue 34 item 9: calibration.png's title had no unit, there was no residual
    panel, and what the error bars meant was not said."""
    from types import SimpleNamespace as NS

    plot, figs = captured
    res = [{"row": k, "quantity": "D", "observed": 400.0 + k, "model": 401.0 + 0.5 * k,
            "sigma": 5.0, "weighted_residual": (1.0 - 0.5 * k) / 5.0, "band95": 3.0,
            "controls": {"wave.up": 100.0 + 10 * k}} for k in range(4)]
    result = NS(residuals=res, names=["compaction.muc"], best={"compaction.muc": 70.5},
                stderr={"compaction.muc": 7.4}, chi2=1.2, dof=3)
    plot.calibration_figure(result, tmp_path / "c.png")
    fig = figs[0]
    title = fig._suptitle.get_text()
    assert "muc = 70.5 +- 7.4 kg/(m s)" in title and "1 standard error" in title
    data, resid = fig.axes[0], fig.axes[1]
    texts = [t.get_text() for t in data.get_legend().get_texts()]
    assert "observed +- 1 sigma (given)" in texts
    assert "model, 95 % band (first order)" in texts
    assert resid.get_ylabel() == "(model - observed) / sigma [-]"
    (pts,) = [ln for ln in resid.lines if len(ln.get_xdata()) == 4]
    assert list(pts.get_ydata()) == pytest.approx([r["weighted_residual"] for r in res])


def test_sensitivity_histograms_carry_the_output_unit(tmp_path, captured):
    """issue 34 item 9: the sensitivity histogram's axis had no unit."""
    from types import SimpleNamespace as NS

    plot, figs = captured
    rng = np.random.default_rng(1)
    result = NS(outputs=["T_peak", "my_output"], names=["compaction.muc"],
                indices={o: {"spearman": {"compaction.muc": 0.5}} for o in
                         ("T_peak", "my_output")},
                Y={"T_peak": rng.normal(500, 5, 50), "my_output": rng.normal(0, 1, 50)},
                X=np.zeros((50, 1)), method="montecarlo")
    plot.sensitivity_figure(result, tmp_path / "s.png")
    labels = [a.get_xlabel() for a in figs[0].axes]
    assert "T_peak [K]" in labels and "my_output (unit not known)" in labels


def test_size_class_figures_name_their_class(tmp_path, captured):
    """issue 34 item 9: a size class's own figures did not say which class they show."""
    plot, figs = captured
    bed = fh.solve_wave(up=300.0, grain="fem", nr=8, material=fh.HMX.replace(
        grain__R0=fh.GrainSizes.table([20e-6, 10e-6], [0.3, 0.7])))
    plot.radii_figure(bed.classes[1], tmp_path / "r.png")
    title = figs[0].axes[0].get_title()
    assert "grain radius R0 = 20 um (diameter 40 um)" in title
    assert "size class 2 of 2, mass fraction 30 %" in title
