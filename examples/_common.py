"""Shared command-line handling of the example scripts (not an example itself)."""

from __future__ import annotations

import argparse
from pathlib import Path


def parse(description: str, default_out: str) -> argparse.Namespace:
    """``--out DIR`` (created if missing) and ``--small`` (a quick, coarse version)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--out", default=default_out, help=f"output folder (default {default_out})")
    ap.add_argument("--small", action="store_true",
                    help="coarse and quick (what the test suite runs)")
    args = ap.parse_args()
    args.out = Path(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    return args
