"""Exporters: CSV and meshio/VTK files for ParaView, and the files of a run.

The atomic-write helpers they use live in :mod:`femhotspot.files` (re-exported here).
"""

from __future__ import annotations

from pathlib import Path

from .files import OutputFolder, atomic_write_bytes, atomic_write_text, json_default

__all__ = ["atomic_write_bytes", "atomic_write_text", "OutputFolder", "write_csv",
           "write_bulk_vtu", "write_grain_vtu", "write_grain_series", "write_bulk_csv",
           "VTU_BULK_ARRAYS", "VTU_GRAIN_ARRAYS", "export_result", "json_default",
           "write_piston_series"]


def write_csv(path: Path, columns: dict, header_units: dict | None = None) -> None:
    """Write equal-length columns as CSV (atomically); headers carry units in brackets."""
    import numpy as np

    names = list(columns)
    units = header_units or {}
    head = ",".join(f"{n} [{units[n]}]" if units.get(n) else n for n in names)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    lines = [head] + [",".join(f"{v:.10g}" for v in row) for row in data]
    atomic_write_text(path, "\n".join(lines) + "\n")


# ------------------------------------------------------------------ ParaView
#: Point arrays of the bulk profile (bulk.vtu).
VTU_BULK_ARRAYS = ("phi", "phit", "rhos", "Ps", "P", "u", "T_bulk", "S_compaction",
                   "S_compression", "rc", "r0", "R", "nc", "plastic_strain", "B", "t")
#: Point arrays of the grain field (grain.vtu and the series).
VTU_GRAIN_ARRAYS = ("T", "H", "liquid_fraction")


def _grain_arrays(result) -> tuple[str, ...]:
    """The grain point arrays present: ``reacted`` too for a reacting run."""
    return VTU_GRAIN_ARRAYS + (("reacted",) if getattr(result, "reacted", None) is not None
                               else ())


def _meshio():
    import meshio

    return meshio


def _write_vtu(path: Path, mesh, field_data: dict[str, float] | None = None) -> None:
    """meshio's VTU, plus VTK field data (one value per name), which meshio's VTU
    writer (5.x) drops: the ``<FieldData>`` block goes where VTK's XML format has it,
    first in ``<UnstructuredGrid>`` (VTK, ParaView and meshio's reader read it)."""
    _meshio().write(path, mesh, file_format="vtu")
    if not field_data:
        return
    block = "<FieldData>" + "".join(
        f'<DataArray type="Float64" Name="{name}" NumberOfTuples="1" format="ascii">'
        f"{float(value)!r}</DataArray>" for name, value in field_data.items()) + \
        "</FieldData>"
    text = Path(path).read_text()
    tag = "<UnstructuredGrid>"
    if tag not in text:
        raise RuntimeError(f"unexpected VTU layout from meshio in {path}")
    Path(path).write_text(text.replace(tag, tag + block, 1))


def write_bulk_vtu(result, path: Path) -> None:
    """The bulk profile as a VTU polyline along x = xi [m] (y = z = 0), SI point arrays."""
    import numpy as np

    meshio = _meshio()
    n = result.xi.size
    pts = np.zeros((n, 3))
    pts[:, 0] = result.xi
    cells = [("line", np.column_stack([np.arange(n - 1), np.arange(1, n)]))]
    data = {name: np.ascontiguousarray(getattr(result, name), dtype=float)
            for name in VTU_BULK_ARRAYS}
    fd = {"D": float(result.D), "up": float(result.up)}
    if getattr(result, "regime", "single") == "two-wave":
        # both waves on one line: "wave" tells them apart (0 precursor, 1 plastic),
        # the field data says where the yield state between them is
        data["wave"] = (result.xi < result.xi_yield).astype(float)
        fd.update({"xi_yield": float(result.xi_yield), "D_precursor": float(result.D_precursor),
                   "phi_yield": float(result.phi_yield)})
    _write_vtu(path, meshio.Mesh(pts, cells, point_data=data), fd)


def write_grain_vtu(result, path: Path) -> None:
    """The grain field over (xi, r) as a VTU of quads: x = xi [m], y = y_scale r.

    The grain (microns) is ~1000x smaller than the wave (millimetres): drawn to scale,
    ParaView's default view of the field is a blank line.  So y is the radius stretched
    by ``y_scale`` = (xi extent) / (2 r0) [-], which makes the plot twice as wide as it is
    tall; the factor is the field data ``y_scale`` and the true radius [m] the point
    array ``r`` (colour by, or PlotOverLine against, ``r``).
    """
    import numpy as np

    meshio = _meshio()
    xi, r = result.grain_xi, result.grain_r
    nx, nr = xi.size, r.size
    extent = float(np.ptp(xi)) if xi.size > 1 else 0.0
    y_scale = extent / (2.0 * float(r[-1])) if extent > 0 and r[-1] > 0 else 1.0
    X, R = np.meshgrid(xi, r, indexing="ij")
    pts = np.column_stack([X.ravel(), y_scale * R.ravel(), np.zeros(X.size)])
    idx = np.arange(nx * nr).reshape(nx, nr)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(),
                             idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
    data = {name: np.ascontiguousarray(getattr(result, name), dtype=float).ravel()
            for name in _grain_arrays(result)}
    data["r"] = R.ravel().astype(float)
    _write_vtu(path, meshio.Mesh(pts, [("quad", quads)], point_data=data),
               {"y_scale": y_scale})


def write_grain_series(result, folder: Path, name: str = "grain_series") -> Path:
    """One radial profile per stored xi station, as VTUs and a ParaView ``.pvd``.

    The profiles are polylines along x = r [m]; the ``.pvd`` timestep of each is the
    material time since the grain passed the wave head [s] (each file also carries its
    xi [m] as field data), so ParaView's animation controls step along the wave.
    Paths in the ``.pvd`` are relative to it, so the series opens from any folder.
    """
    from xml.sax.saxutils import quoteattr

    import numpy as np

    meshio = _meshio()
    sub = folder / name
    sub.mkdir()
    r = result.grain_r
    pts = np.zeros((r.size, 3))
    pts[:, 0] = r
    cells = [("line", np.column_stack([np.arange(r.size - 1), np.arange(1, r.size)]))]
    times = np.interp(-result.grain_xi, -result.xi, result.t)
    entries = []
    for i, (x, t) in enumerate(zip(result.grain_xi, times)):
        fname = f"{name}/profile_{i:05d}.vtu"
        data = {k: np.ascontiguousarray(getattr(result, k)[i], dtype=float)
                for k in _grain_arrays(result)}
        _write_vtu(folder / fname, meshio.Mesh(pts, cells, point_data=data),
                   {"xi": x, "t": t})
        entries.append(f'    <DataSet timestep="{t:.12e}" group="" part="0" '
                       f'file={quoteattr(fname)}/>')
    pvd = folder / f"{name}.pvd"
    atomic_write_text(pvd, '<?xml version="1.0"?>\n'
                      '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                      '  <Collection>\n' + "\n".join(entries) +
                      '\n  </Collection>\n</VTKFile>\n')
    return pvd


def write_bulk_csv(result, path: Path) -> None:
    """All bulk arrays as CSV, one row per xi, headers with units."""
    from .steady.result import BULK_FIELDS

    write_csv(path, {k: getattr(result, k) for k in BULK_FIELDS}, BULK_FIELDS)


def export_result(result, folder: Path, formats=("png",), companion=None,
                  figures: bool = True) -> list[str]:
    """Write every output file of one run into ``folder`` (which must exist).

    Files: ``summary.json``, ``config.toml``, ``result.npz``, ``bulk.csv``, ``bulk.vtu``
    and, with a grain model, ``grain.vtu`` and the series ``grain_series.pvd`` (+ its
    folder), then the figures (see :func:`femhotspot.plot.run_figures`).  Returns the
    names written.
    """
    import json

    from ._version import __version__
    from .config import save_config

    folder = Path(folder)
    names = []
    from .steady.result import SUMMARY_UNITS

    head = result.summary()
    summary = {"summary": head, "units": {k: SUMMARY_UNITS.get(k, "") for k in head},
               "info": result.info, "femhotspot": __version__}
    atomic_write_text(folder / "summary.json",
                      json.dumps(summary, indent=2, default=json_default) + "\n")
    names.append("summary.json")
    if result.config is not None:
        save_config(result.config, folder / "config.toml")
        names.append("config.toml")
    result.save(folder / "result.npz")
    write_bulk_csv(result, folder / "bulk.csv")
    write_bulk_vtu(result, folder / "bulk.vtu")
    names += ["result.npz", "bulk.csv", "bulk.vtu"]
    if result.has_grain:
        write_grain_vtu(result, folder / "grain.vtu")
        write_grain_series(result, folder)
        names += ["grain.vtu", "grain_series.pvd", "grain_series/"]
    if figures:
        from .plot import run_figures

        names += run_figures(result, folder, formats, companion)
    return names


def export_bed(result, folder: Path, formats=("png",), figures: bool = True) -> list[str]:
    """Write a bed of several grain sizes (:class:`~femhotspot.steady.bed.BedResult`).

    Files: ``summary.json`` (the bed's summary), ``config.toml`` (the distribution in
    ``[grain] R0``), ``result.npz`` (every class, lossless), ``classes.csv`` (one row per
    class), ``grain_sizes.png`` and, per class, a folder ``class_<i>_<R0>um/`` with the
    files of a single-size run (:func:`export_result`; its ``config.toml`` reruns that
    class alone).  Returns the names written.
    """
    import csv
    import io as _io
    import json

    from ._version import __version__
    from .config import save_config
    from .steady.bed import CLASS_KEYS
    from .steady.result import SUMMARY_UNITS

    folder = Path(folder)
    head = result.summary()
    units = {k: SUMMARY_UNITS.get(k, "") for k in head}
    units.update({"class_R0": "m", "class_T_peak": "K", "class_t_ignition": "s",
                  "R0_median": "m", "R0_T_peak": "m", "R0_ignition": "m",
                  **{k: "-" for k in CLASS_KEYS if k not in ("class_R0", "class_T_peak",
                                                            "class_t_ignition")},
                  "ignited_mass_fraction": "-"})
    atomic_write_text(folder / "summary.json", json.dumps(
        {"summary": head, "units": units, "info": result.info, "femhotspot": __version__},
        indent=2, default=json_default) + "\n")
    names = ["summary.json"]
    if result.config is not None:
        save_config(result.config, folder / "config.toml")
        names.append("config.toml")
    result.save(folder / "result.npz")
    rows = result.class_rows()
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = list(rows[0])
    w.writerow([f"{c} [{u}]" if u else c for c, u in zip(cols, (
        "m", "-", "-", "K", "-", "", "s"))])
    for r in rows:
        w.writerow(["" if r[c] is None else r[c] for c in cols])
    atomic_write_text(folder / "classes.csv", buf.getvalue())
    names += ["result.npz", "classes.csv"]
    if figures:
        from .plot import bed_figure

        for fmt in formats:
            bed_figure(result, folder / f"grain_sizes.{fmt}")
            names.append(f"grain_sizes.{fmt}")
    for i, r in enumerate(result.classes):
        sub = folder / f"class_{i}_{1e6 * result.sizes.radii[i]:.4g}um"
        sub.mkdir()
        export_result(r, sub, formats, None, figures=figures)
        names.append(sub.name + "/")
    return names


def export_piston(result, folder: Path, config=None, figures: bool = True,
                  netcdf: bool = False) -> list[str]:
    """Write the output files of one piston run into ``folder`` (which must exist).

    Files: ``summary.json`` (summary, units, diagnostics, version), ``config.toml``
    (with ``config``), ``result.npz``, the ParaView series ``piston_series.pvd`` (+ its
    folder), with ``netcdf`` the history as ``piston.nc`` (:meth:`PistonResult.to_xarray`
    through :func:`femhotspot.files.write_netcdf`: NetCDF-4, compressed, with h5netcdf;
    NetCDF-3 without; readable by xarray, ncdump, ParaView and any netCDF library)
    and, with ``figures``, the x-t diagrams and profiles
    (:func:`femhotspot.plot.piston_figures`).  Returns the names written.
    """
    import json

    from ._version import __version__
    from .config import save_config
    from .transient.result import PISTON_UNITS

    folder = Path(folder)
    s = result.summary()
    atomic_write_text(folder / "summary.json", json.dumps(
        {"summary": s, "units": {k: PISTON_UNITS.get(k, "") for k in s},
         "info": result.info, "femhotspot": __version__},
        indent=2, default=json_default) + "\n")
    names = ["summary.json"]
    if config is not None:
        save_config(config, folder / "config.toml")
        names.append("config.toml")
    result.save(folder / "result.npz")
    write_piston_series(result, folder)
    names += ["result.npz", "piston_series.pvd", "piston_series/"]
    if netcdf:
        from .files import write_netcdf

        write_netcdf(result.to_xarray(), folder / "piston.nc")
        names.append("piston.nc")
    if figures:
        from .plot import piston_figures

        names += piston_figures(result, folder,
                                material=None if config is None else config.material)
    return names


def write_piston_series(result, folder: Path, name: str = "piston_series") -> Path:
    """The bed at every snapshot as VTU polylines along x [m] and a ParaView ``.pvd``
    whose timesteps are the physical times [s] (relative paths: opens from anywhere);
    with a gas phase the pore gas's pressure ``Pg``, its mass fraction ``Y`` and the
    burnt fraction ``burnt`` too."""
    from xml.sax.saxutils import quoteattr

    import numpy as np

    meshio = _meshio()
    sub = folder / name
    sub.mkdir()
    nc = result.m.size
    cells = [("line", np.column_stack([np.arange(nc - 1), np.arange(1, nc)]))]
    keys = ["phi", "phit", "rhos", "Ps", "P", "u", "T_bulk"]
    if result.T_peak_history is not None:
        keys += ["T_grain_max", "T_peak_history"]
    if result.Pg is not None:
        keys += ["Pg", "Y", "burnt"]        # the gas phase and the burn
    entries = []
    for k, t in enumerate(result.t):
        pts = np.zeros((nc, 3))
        pts[:, 0] = result.x[k]
        data = {key: np.ascontiguousarray(getattr(result, key)[k], dtype=float)
                for key in keys}
        data["m"] = np.ascontiguousarray(result.m, dtype=float)
        fname = f"{name}/bed_{k:05d}.vtu"
        _write_vtu(folder / fname, meshio.Mesh(pts, cells, point_data=data), {"t": t})
        entries.append(f'    <DataSet timestep="{t:.12e}" group="" part="0" '
                       f'file={quoteattr(fname)}/>')
    pvd = folder / f"{name}.pvd"
    atomic_write_text(pvd, '<?xml version="1.0"?>\n'
                      '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                      '  <Collection>\n' + "\n".join(entries) +
                      '\n  </Collection>\n</VTKFile>\n')
    return pvd
