"""Writing files whole or not at all: the bottom layer every writer uses.

:func:`atomic_write_bytes` (temporary file, fsync, rename), :class:`OutputFolder` (a
folder written whole or not at all, with the cleanup of what killed runs left), and the
JSON hook for numpy values.  Nothing here imports any other femhotspot module but
:mod:`femhotspot.errors`, so results, configurations and exporters can all use it.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "OutputFolder", "json_default",
           "save_result_npz", "read_result_npz", "check_result_arrays",
           "check_result_scalars"]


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

    Files are written into a hidden temporary sibling folder, which leaving the
    ``with`` block renames into place.  An existing folder is refused unless ``force``
    is true, in which case it is replaced only once the new one is complete.
    :meth:`check` validates the target before any work is done, so bad targets fail
    fast; the commit looks again, under a lock on the parent folder, so a folder that
    appeared while the run computed (another run into the same ``--out``, or a user's
    ``mkdir``) is never replaced without ``force``: the commit raises InputError, the
    folder is left as it is, and this run's complete output is moved to a visible
    sibling ``<name>-<pid>`` that the message names.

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
            if pid.isdigit() and not pid_alive(int(pid)):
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

        from .errors import InputError

        assert self.tmp is not None
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return
        os.chmod(self.tmp, 0o777 & ~_umask())
        old = None
        # the check at the start is not enough: another run, or the user, may have made
        # the folder while this one computed.  Commits into one parent folder take turns
        # (a lock on the parent), so the look and the rename below are one step for every
        # femhotspot process; the rename itself refuses an existing name where the
        # kernel can (renameat2), which covers a user's mkdir at that very moment.
        with _locked(self.path.absolute().parent):
            if self.path.exists() or self.path.is_symlink():
                if not self.force:
                    kept = self._keep_aside()
                    raise InputError(
                        f"output folder {str(self.path)!r} appeared while this run was "
                        "computing (another run, or you, made it); it is left as it is, "
                        "not replaced without --force. This run's output is complete in "
                        f"{str(kept)!r}")
                old = self.path.with_name(f".{self.path.name}.old-{os.getpid()}.partial")
                os.replace(self.path, old)
            try:
                _rename_noreplace(self.tmp, self.path)
            except FileExistsError:
                kept = self._keep_aside()
                raise InputError(
                    f"output folder {str(self.path)!r} appeared at the moment this run "
                    "committed; it is left as it is. This run's output is complete in "
                    f"{str(kept)!r}") from None
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def _keep_aside(self) -> Path:
        """Move the finished temporary folder to a visible sibling that does not exist
        (``<name>-<pid>``, then ``-2``, ...) and return it: a result that could not take
        its name is not thrown away."""
        assert self.tmp is not None
        base = f"{self.path.name}-{os.getpid()}"
        for n in range(1000):
            cand = self.path.with_name(base if n == 0 else f"{base}-{n + 1}")
            try:
                _rename_noreplace(self.tmp, cand)
                return cand
            except FileExistsError:
                continue
        raise OSError(f"no free name beside {str(self.path)!r} for this run's output "
                      f"(it is in {str(self.tmp)!r})")


class _locked:
    """An exclusive lock on a folder (``flock`` on the folder itself, no lock file)
    while the ``with`` block runs; a no-op where the platform has no ``fcntl``."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.fd: int | None = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:      # not POSIX: commits are not serialised there
            return self
        self.fd = os.open(self.folder, os.O_RDONLY)
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.close(self.fd)       # closing the descriptor releases the lock
            self.fd = None


def _rename_noreplace(src: Path, dst: Path) -> None:
    """Rename ``src`` to ``dst``; FileExistsError if ``dst`` exists.

    Linux's renameat2(RENAME_NOREPLACE) makes the refusal atomic; elsewhere (or on a
    file system without it) the check and the rename are two steps, which the caller's
    lock makes one for femhotspot's own processes.  A plain rename would replace an
    empty folder of that name without a word."""
    lib = _libc()
    if lib is not None:
        import ctypes

        at_fdcwd, noreplace = -100, 1
        rc = lib.renameat2(at_fdcwd, os.fsencode(src), at_fdcwd, os.fsencode(dst),
                           noreplace)
        if rc == 0:
            return
        err = ctypes.get_errno()
        if err == errno.EEXIST:
            raise FileExistsError(errno.EEXIST, os.strerror(err), str(dst))
        if err not in (errno.EINVAL, errno.ENOSYS):
            raise OSError(err, os.strerror(err), str(dst))
    if os.path.lexists(dst):
        raise FileExistsError(errno.EEXIST, "exists", str(dst))
    os.rename(src, dst)


_LIBC: list = []


def _libc():
    """The C library's renameat2, or None where there is none (cached)."""
    if not _LIBC:
        fn = None
        try:
            import ctypes
            import ctypes.util

            lib = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
            fn = getattr(lib, "renameat2", None)
            if fn is not None:
                fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int,
                               ctypes.c_char_p, ctypes.c_uint]
                fn.restype = ctypes.c_int
        except (OSError, AttributeError):
            fn = None
        _LIBC.append(None if fn is None else lib)
    return _LIBC[0]


def pid_alive(pid: int) -> bool:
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


def json_default(obj):
    """``json.dumps(default=...)`` hook for numpy scalars and arrays."""
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def optional_module(name: str, extra: str = "data"):
    """Import an optional package, or raise an ImportError that says how to get it."""
    import importlib

    try:
        return importlib.import_module(name)
    except ImportError:
        raise ImportError(f"this needs {name}: pip install 'femhotspot[{extra}]' (or pip "
                          f"install {name})") from None


def cf_units(unit: str) -> str:
    """A unit as CF / UDUNITS (and pint-xarray) spell it: "1" for a dimensionless
    quantity (femhotspot's tables write "-"), "" for a flag, the rest as it is."""
    return "1" if unit == "-" else unit


def netcdf_attrs(values: dict) -> dict:
    """Scalars that netCDF attributes can hold: numbers and strings (booleans become
    "true"/"false"; None and containers are left out)."""
    import numpy as np

    out = {}
    for k, v in values.items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = "true" if v else "false"
        elif isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v):
            out[k] = float(v) if isinstance(v, (float, np.floating)) else int(v)
        elif isinstance(v, str):
            out[k] = v
    return out


def summary_dataset_parts(summary: dict, units: dict, taken) -> tuple[dict, dict]:
    """A summary as CF wants it in a dataset: ``(variables, attrs)``.

    Each finite number becomes a 0-d variable with its ``units`` (so that pint-xarray,
    ncdump and ParaView read the unit with the value; before, ~80 global attributes
    ``units_<key>`` stood beside bare numbers), named as its key, or ``<key>_summary``
    where an array of the dataset (``taken``) has that name; words and flags stay
    global attributes ("true"/"false" for a flag)."""
    variables: dict = {}
    attrs: dict = {}
    for k, v in netcdf_attrs(summary).items():
        if isinstance(v, str):
            attrs[k] = v
            continue
        name = f"{k}_summary" if k in taken else k
        unit = units.get(k)
        meta = {"long_name": f"summary: {k}"}
        if unit:
            meta["units"] = cf_units(unit)
        variables[name] = ((), v, meta)
    return variables, attrs


def write_netcdf(ds, path) -> str:
    """Write an xarray dataset to ``path`` whole or not at all; returns the format.

    NetCDF-4 (HDF5, each variable zlib-compressed) through h5netcdf when it is
    installed (``femhotspot[data]`` brings it), else NetCDF-3 (64-bit offset) through
    SciPy, which every netCDF reader opens too."""
    try:
        import h5netcdf  # noqa: F401
        import h5py  # noqa: F401  (h5netcdf >= 1.4 leaves its backend to an extra)

        engine, fmt = "h5netcdf", "NETCDF4"
        encoding = {k: {"zlib": True, "complevel": 4} for k, v in ds.data_vars.items()
                    if v.ndim > 0}
    except ImportError:
        engine, fmt, encoding = "scipy", "NETCDF3_64BIT", None
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        ds.to_netcdf(tmp, engine=engine, format=fmt, encoding=encoding)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return fmt


def save_result_npz(obj, path, fmt: str) -> None:
    """Write a dataclass result as one lossless ``.npz``, whole or not at all.

    Its numpy arrays become members; every other field goes into the JSON member
    ``__meta__`` (an object with ``to_dict()``, a configuration, as that dict), with
    ``format`` = ``fmt`` and ``version`` 1.  ``path`` is a file name or a writable
    binary file object (a sweep packs results into bytes with ``io.BytesIO``).  The one
    writer of WaveResult and PistonResult files.
    """
    import dataclasses
    import io
    import json

    import numpy as np

    arrays: dict = {}
    meta: dict = {"format": fmt, "version": 1}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            arrays[f.name] = v
        elif hasattr(v, "to_dict"):
            meta[f.name] = v.to_dict()
        else:
            meta[f.name] = v.item() if isinstance(v, np.generic) else v
    buf = io.BytesIO()
    np.savez_compressed(buf, __meta__=np.array(json.dumps(meta, default=json_default)),
                        **arrays)
    if hasattr(path, "write"):
        path.write(buf.getvalue())
    else:
        atomic_write_bytes(Path(path), buf.getvalue())


def read_result_npz(path, fmt: str) -> tuple[dict, dict, str]:
    """Read a file :func:`save_result_npz` wrote: ``(arrays, meta, name)``, ``name``
    the file as messages quote it.

    A missing file, a folder, a damaged file or one of another kind (its ``format`` is
    not ``fmt``) is an InputError that names the file and says to re-run the case.
    """
    import json
    import zipfile

    import numpy as np

    from .errors import InputError

    p = path if hasattr(path, "read") else Path(path)
    name = "the result data" if hasattr(path, "read") else repr(str(p))
    try:
        with np.load(p, allow_pickle=False) as z:
            meta = json.loads(str(z["__meta__"]))
            arrays = {k: z[k] for k in z.files if k != "__meta__"}
    except FileNotFoundError:
        raise InputError(f"result file {name} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"result file {name} is a folder; give its result.npz") from None
    except (ValueError, KeyError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{name} is not a readable femhotspot result (.npz): it is "
                         f"damaged or of another kind ({type(exc).__name__}: {exc}); "
                         "re-run the case to recreate it") from None
    if not isinstance(meta, dict) or meta.get("format") != fmt:
        kind = meta.get("format") if isinstance(meta, dict) else None
        raise InputError(f"{name} is not a {fmt} file"
                         + (f" (it holds a {kind})" if isinstance(kind, str) else ""))
    return arrays, meta, name


def check_result_arrays(name: str, arrays: dict, spec: dict) -> None:
    """Refuse a loaded result whose arrays do not fit together (a damaged or hand-edited
    file), naming the file and the array.

    ``spec`` maps an array's name to ``(dims, finite, required)``: ``dims`` a tuple of
    dimension names (every array that names a dimension must agree on its length; a
    trailing ``"..."`` allows more axes), ``finite`` whether every value must be finite,
    ``required`` whether the array must be there.
    """
    import numpy as np

    from .errors import InputError

    sizes: dict[str, tuple[int, str]] = {}
    for key, (dims, finite, required) in spec.items():
        a = arrays.get(key)
        if a is None:
            if required:
                raise InputError(f"{name} is damaged: it lacks the array {key!r}; re-run "
                                 "the case to recreate it")
            continue
        a = np.asarray(a)
        if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
            raise InputError(f"{name} is damaged: its array {key!r} holds {a.dtype} values, "
                             "not numbers; re-run the case to recreate it")
        open_end = bool(dims) and dims[-1] == "..."
        named = dims[:-1] if open_end else dims
        if a.ndim < len(named) or (not open_end and a.ndim != len(named)):
            raise InputError(f"{name} is damaged: its array {key!r} has shape {a.shape}, "
                             f"expected ({', '.join(named)}); re-run the case to "
                             "recreate it")
        for d, n in zip(named, a.shape):
            if d not in sizes:
                sizes[d] = (n, key)
            elif sizes[d][0] != n:
                raise InputError(f"{name} is damaged: its array {key!r} has shape "
                                 f"{a.shape}, but {sizes[d][1]!r} gives {d} = "
                                 f"{sizes[d][0]}; re-run the case to recreate it")
        if finite and not np.all(np.isfinite(a)):
            raise InputError(f"{name} is damaged: its array {key!r} holds non-finite "
                             "values; re-run the case to recreate it")


def check_result_scalars(name: str, meta: dict, spec: dict) -> None:
    """Refuse a loaded result whose metadata scalars are not what they must be:
    ``spec`` maps a key to ``"real"`` (a finite number, not a flag), ``"real?"`` (that
    or None), ``"int"``, ``"bool"`` or ``"dict"``; a key absent from ``meta`` is left
    to the caller (a default or a missing-field error)."""
    import math
    import numbers

    from .errors import InputError

    for key, kind in spec.items():
        if key not in meta:
            continue
        v = meta[key]
        if kind == "real?" and v is None:
            continue
        if kind in ("real", "real?"):
            ok = (isinstance(v, numbers.Real) and not isinstance(v, bool)
                  and math.isfinite(v))
            what = "a finite number"
        elif kind == "int":
            ok = isinstance(v, numbers.Integral) and not isinstance(v, bool)
            what = "an integer"
        elif kind == "bool":
            ok = isinstance(v, bool)
            what = "a flag (true or false)"
        else:
            ok = isinstance(v, dict)
            what = "a mapping"
        if not ok:
            raise InputError(f"{name} is damaged: {key!r} is {v!r}, not {what}; re-run "
                             "the case to recreate it")
