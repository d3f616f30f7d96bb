"""File output: atomic writes, CSV, and meshio/VTK export for ParaView."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "OutputFolder", "write_csv"]


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (temporary file, then rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
        if not os.access(parent, os.W_OK | os.X_OK):
            raise InputError(f"cannot write into {str(parent)!r} (permission denied); "
                             "choose a writable --out")

    def __enter__(self) -> Path:
        self.check()
        parent = self.path.absolute().parent
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".partial",
                                         dir=parent))
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        import shutil

        assert self.tmp is not None
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return
        os.chmod(self.tmp, 0o755)
        old = None
        if self.path.exists():
            old = self.path.with_name(f".{self.path.name}.old-{os.getpid()}")
            os.replace(self.path, old)
        os.replace(self.tmp, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def write_csv(path: Path, columns: dict, header_units: dict | None = None) -> None:
    """Write equal-length columns as CSV (atomically); headers carry units in brackets."""
    import numpy as np

    names = list(columns)
    units = header_units or {}
    head = ",".join(f"{n} [{units[n]}]" if units.get(n) else n for n in names)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    lines = [head] + [",".join(f"{v:.10g}" for v in row) for row in data]
    atomic_write_text(path, "\n".join(lines) + "\n")
