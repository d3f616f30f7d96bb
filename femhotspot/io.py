"""File output: atomic writes, CSV, and meshio/VTK export for ParaView."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "OutputFolder", "write_csv",
           "write_bulk_vtu", "write_grain_vtu", "write_grain_series", "write_bulk_csv",
           "VTU_BULK_ARRAYS", "VTU_GRAIN_ARRAYS", "export_result", "json_default"]


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (temporary file, then rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp's 0600 is not what users expect
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: Path, text: str) -> None:
    """Text version of :func:`atomic_write_bytes` (UTF-8)."""
    atomic_write_bytes(path, text.encode("utf-8"))


class OutputFolder:
    """An output folder written whole or not at all.

    Files are written into a hidden temporary sibling folder; :meth:`commit` renames
    it into place.  An existing folder is refused unless ``force`` is true, in which
    case it is replaced only once the new one is complete.  :meth:`check` validates
    the target before any work is done, so bad targets fail fast.

    Parameters
    ----------
    path : str or Path
        The folder to create.
    force : bool
        Replace an existing folder.
    """

    def __init__(self, path: str | Path, force: bool = False):
        self.path = Path(path)
        self.force = force
        self.tmp: Path | None = None

    def check(self) -> None:
        """Raise InputError if the folder cannot be written."""
        from .errors import InputError

        p = self.path
        here = Path.cwd().resolve()
        target = p.resolve()
        if target == here or target in here.parents or p.name in ("", ".", ".."):
            raise InputError(f"output folder {str(p)!r} is the current folder or one of its "
                             "parents; replacing it would delete what you are working in. "
                             "Choose a new folder name for --out")
        if p.exists() and not p.is_dir():
            raise InputError(f"output path {str(p)!r} exists and is not a folder; "
                             "choose another --out")
        if p.exists() and not self.force:
            raise InputError(f"output folder {str(p)!r} already exists; choose another --out "
                             "or pass --force to replace it")
        parent = p.absolute().parent
        if not parent.is_dir():
            raise InputError(f"cannot create {str(p)!r}: its parent folder {str(parent)!r} "
                             "does not exist")
        try:  # a real probe: permission bits do not tell root or read-only mounts
            probe = tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".probe", dir=parent)
            os.rmdir(probe)
        except OSError as exc:
            raise InputError(f"cannot write into {str(parent)!r} ({exc.strerror}); "
                             "choose a writable --out") from None

    def _stale(self) -> list[Path]:
        """Temporary siblings of this folder left by a killed run (their pid is gone)."""
        parent = self.path.absolute().parent
        out = []
        for q in parent.glob(f".{self.path.name}.*"):
            parts = q.name[len(self.path.name) + 2:].split(".")
            kind = q.name.rsplit(".", 1)[-1]
            if not (q.is_dir() and (kind == "partial" or "old-" in q.name)):
                continue
            pid = parts[0].replace("old-", "")
            if pid.isdigit() and not _alive(int(pid)):
                out.append(q)
        return out

    def __enter__(self) -> Path:
        import shutil

        self.check()
        parent = self.path.absolute().parent
        for q in self._stale():      # the next run cleans what a killed one left
            shutil.rmtree(q, ignore_errors=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.{os.getpid()}.",
                                         suffix=".partial", dir=parent))
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        import shutil

        assert self.tmp is not None
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return
        os.chmod(self.tmp, 0o777 & ~_umask())
        old = None
        if self.path.exists():
            old = self.path.with_name(f".{self.path.name}.old-{os.getpid()}.partial")
            os.replace(self.path, old)
        os.replace(self.tmp, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _alive(pid: int) -> bool:
    """Whether a process of that id exists (on this machine)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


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


def _meshio():
    import meshio

    return meshio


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
    meshio.write(path, meshio.Mesh(pts, cells, point_data=data), file_format="vtu")


def write_grain_vtu(result, path: Path) -> None:
    """The grain field over (xi, r) as a VTU of quads: x = xi [m], y = r [m]."""
    import numpy as np

    meshio = _meshio()
    xi, r = result.grain_xi, result.grain_r
    nx, nr = xi.size, r.size
    X, R = np.meshgrid(xi, r, indexing="ij")
    pts = np.column_stack([X.ravel(), R.ravel(), np.zeros(X.size)])
    idx = np.arange(nx * nr).reshape(nx, nr)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(),
                             idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
    data = {name: np.ascontiguousarray(getattr(result, name), dtype=float).ravel()
            for name in VTU_GRAIN_ARRAYS}
    meshio.write(path, meshio.Mesh(pts, [("quad", quads)], point_data=data),
                 file_format="vtu")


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
                for k in VTU_GRAIN_ARRAYS}
        mesh = meshio.Mesh(pts, cells, point_data=data,
                           field_data={"xi": np.array([x]), "t": np.array([t])})
        meshio.write(folder / fname, mesh, file_format="vtu")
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
    from .result import BULK_FIELDS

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

    from . import __version__
    from .config import save_config

    folder = Path(folder)
    names = []
    summary = {"summary": result.summary(), "info": result.info,
               "femhotspot": __version__}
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


def json_default(obj):
    """``json.dumps(default=...)`` hook for numpy scalars and arrays."""
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")
