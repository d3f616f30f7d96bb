"""A sweep folder's records: its lock, its ``sweep.json``, each case's ``case.json``
with the SHA-256 of its files, and the check that lets a rerun reuse a case only if
its record and files are intact.

A ``case`` here is a :class:`femhotspot.studies.sweep.Case` (its ``key``, ``params``,
``folder_name`` and ``config``); this module sits below the sweep and does not import
it."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

from ..config import RunConfig
from ..errors import InputError

__all__ = ["lock_folder", "file_hashes", "write_record", "default_write", "load_case"]


class _FolderLock:
    """An exclusive ``flock`` on ``folder/.sweep.lock`` (released on close or death)."""

    def __init__(self, path: Path):
        import fcntl

        self.path = path
        self.fh = open(path, "a+")  # noqa: SIM115 - held for the sweep's lifetime
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.seek(0)
            holder = self.fh.read().strip() or "unknown"
            self.fh.close()
            raise InputError(f"sweep folder {str(path.parent)!r} is in use by another "
                             f"sweep (pid {holder}); wait for it to finish, or choose "
                             "another folder") from None
        self.fh.seek(0)
        self.fh.truncate()
        self.fh.write(f"{os.getpid()}\n")
        self.fh.flush()

    def close(self) -> None:
        import fcntl

        if not self.fh.closed:
            fcntl.flock(self.fh, fcntl.LOCK_UN)
            self.fh.close()


def _manifest(axes, base: RunConfig, zip_axes: bool) -> dict:
    return {"axes": {k: [v.item() if hasattr(v, "item") else v for v in vals]
                     for k, vals in axes.items()},
            "zip": bool(zip_axes), "base": base.to_dict()}


def lock_folder(root: Path, axes, base: RunConfig, zip_axes: bool, force: bool):
    """Create/lock the sweep folder, check it holds this sweep, clean dead runs' files."""
    from ..files import OutputFolder, atomic_write_text, pid_alive

    if root.exists() and not root.is_dir():
        raise InputError(f"sweep folder {str(root)!r} exists and is not a folder")
    if not root.exists():
        OutputFolder(root).check()
        root.mkdir(parents=True)
    lock = _FolderLock(root / ".sweep.lock")
    try:
        manifest = _manifest({k: list(v) for k, v in axes.items()}, base, zip_axes)
        mpath = root / "sweep.json"
        others = [p for p in root.iterdir() if p.name not in (".sweep.lock",)]
        if not mpath.exists() and others and not force:
            raise InputError(f"{str(root)!r} exists and is not a sweep folder; choose "
                             "another folder or pass --force")
        if mpath.exists() and not force:
            try:
                old = json.loads(mpath.read_text())
            except ValueError:
                old = None
            if old != json.loads(json.dumps(manifest, default=str)):
                raise InputError(f"{str(root)!r} holds a different sweep (other axes or "
                                 "base settings); choose another folder, or --force to "
                                 "add to it")
        atomic_write_text(mpath, json.dumps(manifest, indent=2, default=str) + "\n")
        for stale in root.glob(".*.partial"):   # left by a killed run: its pid is gone
            pid = stale.name.split(".")[2] if stale.name.count(".") >= 3 else ""
            if not (pid.isdigit() and pid_alive(int(pid))):
                shutil.rmtree(stale, ignore_errors=True)
    except BaseException:
        lock.close()
        raise
    return lock


def file_hashes(folder: Path) -> dict[str, str]:
    """SHA-256 of every file below ``folder`` (relative names), for the resume check."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name != "case.json":
            out[p.relative_to(folder).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def write_record(path: Path, case, rec: dict) -> None:
    from ..files import atomic_write_text, json_default

    data = {"key": case.key, "params": case.params, **rec}
    atomic_write_text(path, json.dumps(data, indent=2, default=json_default) + "\n")


def default_write(case, packed: bytes, tmp: Path) -> None:
    import io

    from ..io import export_bed, export_piston, export_result
    from ..steady.bed import BedResult, load_steady
    from ..transient import PistonResult

    if case.config.piston.transient:
        export_piston(PistonResult.load(io.BytesIO(packed)), tmp, case.config,
                      figures=False)
        return
    res = load_steady(io.BytesIO(packed))
    if isinstance(res, BedResult):
        export_bed(res, tmp, figures=False)
    else:
        export_result(res, tmp, figures=False)


def load_case(root: Path, case) -> dict | None:
    """The finished record of a case, if its record and all its files are intact.

    Only final outcomes are reused (``ok`` and model failures); a record whose files
    are missing or changed, or that cannot be read, means the case is recomputed.
    """
    folder = root / case.folder_name
    p = folder / "case.json"
    if not p.exists():
        return None
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("key") != case.key or data.get(
            "status") not in ("ok", "failed"):
        return None
    files = data.get("files")
    if not isinstance(files, dict) or (data["status"] == "ok" and "result.npz" not in files):
        return None
    try:
        if file_hashes(folder) != files:
            return None
    except OSError:
        return None
    return {k: v for k, v in data.items() if k not in ("key", "params", "files")}
