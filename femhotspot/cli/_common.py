"""What the ``femhotspot`` commands share: exit codes, option parsers and helpers,
JSON and table printing, the run's closing report, executors from options.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from ..errors import (
    InputError,
)

EXIT_OK, EXIT_INPUT, EXIT_NUMERICAL, EXIT_LOST = 0, 2, 3, 4


def parse_speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    return value


def print_json(data: dict, units: dict | None = None) -> None:
    """Print ``data`` as JSON; with ``units``, a "units" entry gives the unit of every
    key of ``data`` that has one (as summary.json does)."""
    if units is not None and isinstance(data, dict):
        data = {**data, "units": {k: units[k] for k in data if k in units}}

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    from ..io import json_default

    print(json.dumps(clean(data), default=json_default, indent=2))


# ------------------------------------------------------- shared run options
def add_run_options(p: argparse.ArgumentParser, out_default: str | None) -> None:
    """The options every command that solves waves shares."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--D", type=parse_speed, metavar="SPEED", help="wave speed [m/s]")
    g.add_argument("--up", type=parse_speed, metavar="SPEED", help="piston speed [m/s]")
    p.add_argument("--phi0", type=float, help="initial solid volume fraction")
    p.add_argument("--omega", type=float, help="relaxation-rate ratio Omega")
    p.add_argument("--omega-speed", type=float, metavar="D",
                   help="the wave speed [m/s] Omega refers to (default: the wave's own; "
                        "a two-wave structure, 14.4 < up < 106.07 m/s, needs it or --mut)")
    p.add_argument("--mut", type=float, help="no-load relaxation time [s] (instead of "
                                             "--omega)")
    p.add_argument("--config", metavar="FILE.toml", help="configuration file (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   dest="overrides", help="override one setting (repeatable)")
    p.add_argument("--out", default=out_default, metavar="DIR",
                   help=f"output folder (default: ./{out_default})" if out_default
                   else "output folder")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no messages")


def config_from_args(args: argparse.Namespace):
    """Defaults -> --config file -> --D/--up/--phi0/--omega -> --set overrides."""
    from ..config import load_config

    extra = []
    if args.D is not None:
        extra.append(f"wave.D={args.D!r}")
    if args.up is not None:
        extra.append(f"wave.up={args.up!r}")
    if args.phi0 is not None:
        extra.append(f"wave.phi0={args.phi0!r}")
    for name in ("omega", "omega_speed", "mut"):
        if getattr(args, name, None) is not None:
            extra.append(f"wave.{name}={getattr(args, name)!r}")
    cfg = load_config(args.config, extra + list(args.overrides))
    from ..checks import check_phi0, check_speed

    check_phi0(cfg.wave.phi0, cfg.material)
    for name in ("D", "up"):
        value = getattr(cfg.wave, name)
        if value is not None:
            check_speed(f"wave.{name}", value)
    return cfg


def nr_list(text: str) -> list[int]:
    try:
        vals = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma list of integers") from None
    if not vals or any(v < 2 for v in vals):
        raise argparse.ArgumentTypeError(f"{text!r}: every nr must be an integer >= 2")
    return vals


def companion_run(result, args=None):
    """The same wave with melting switched the other way (for the Figure 4.13 pair).

    This is a second solve; it is announced (unless --quiet or --json) so that nobody
    wonders where the time went, and ``--no-figures`` skips it.
    """

    from ..steady.solve import solve

    cfg = result.config
    if args is not None and not (args.quiet or args.json):
        other = "off" if cfg.hotspot.melting else "on"
        print(f"femhotspot: solving the same wave with melting {other} for melting.png "
              "(the Figure 4.13 pair; --no-figures skips it)", file=sys.stderr)
    hs = dataclasses.replace(cfg.hotspot, melting=not cfg.hotspot.melting)
    return solve(dataclasses.replace(cfg, hotspot=hs))


def r0_label(R0) -> str:
    """A grain radius [m] or a distribution, for a message: the radius the model takes
    and the diameter a bed is quoted by (R0 = 25e-6 is a 50 um grain)."""
    if hasattr(R0, "label"):
        return R0.label()
    return f"{1e6 * R0:.4g} um (radius; diameter {2e6 * R0:.4g} um)"


def rc_text(s: dict) -> str:
    return f"rc_end {s['rc_end'] * 1e6:.4f} um, " if "rc_end" in s else ""


def print_classes(s: dict) -> None:
    """One line per size class of a bed of several grain sizes."""
    print(f"  {s['classes']} grain-size classes (partition {s['partition']}):")
    for i, r in enumerate(s["class_R0"]):
        line = (f"    R0 = {r * 1e6:8.4g} um, mass {s['class_mass_fraction'][i]:.4g}, "
                f"energy x{s['class_energy_factor'][i]:.4g}")
        if "class_T_peak" in s:
            line += f", T_peak {s['class_T_peak'][i]:.2f} K"
        if "class_ignited" in s:
            line += ", ignited" if s["class_ignited"][i] else ", not ignited"
        print(line)


def finish_run(args, result, names: list[str]) -> None:
    if args.json:
        from ..steady.result import SUMMARY_UNITS

        print_json(result.summary(), SUMMARY_UNITS)
    elif not args.quiet:
        s = result.summary()
        if s.get("regime") == "two-wave":
            print(f"femhotspot: two waves, up = {s['up']:.4f} m/s: precursor D = "
                  f"{s['D_precursor']:.4f} m/s ({s['precursor_length'] * 1e3:.4f} mm) to the "
                  f"yield state (phi {s['phi_yield']:.5f}, u {s['u_yield']:.3f} m/s), then "
                  f"the plastic wave D = {s['D']:.4f} m/s, zone {s['zone_length'] * 1e3:.4f} "
                  f"mm (from 1 % of its phi rise), {rc_text(s)}"
                  f"T_bulk_end {s['T_bulk_end']:.2f} K")
        else:
            print(f"femhotspot: D = {s['D']:.4f} m/s, up = {s['up']:.4f} m/s "
                  f"({'supersonic' if s['supersonic'] else 'subsonic'}"
                  f"{', elastic: no plastic work' if s.get('regime') == 'elastic' else ''}), "
                  f"zone {s['zone_length'] * 1e3:.4f} mm (from 1 % of the phi rise), "
                  f"{rc_text(s)}T_bulk_end {s['T_bulk_end']:.2f} K")
        if "T_peak" in s:
            print(f"  hot spot: T_peak {s['T_peak']:.2f} K at xi = {s['xi_T_peak'] * 1e3:.4f} mm, "
                  f"liquid fraction {s['liquid_fraction_max']:.5f}, "
                  f"ledger error {s['energy_error_max']:.1e} (closes by construction: a "
                  "solver check; the physics check is the bulk's E_c + E_p = Cv dT)")
            if s.get("plateau_spread") is not None:
                print(f"  between the waves: a dwell on the plateau changes T_peak by at most "
                      f"{s['plateau_spread']:.2f} K (the grain's spread at the yield state)")
        if "classes" in s:
            print_classes(s)
        if "ignited" in s:
            if s["ignited"] and "classes" in s:
                print(f"  ignition ({s['kinetics']}): first class R0 = "
                      f"{s['R0_ignition'] * 1e6:.4g} um at t = {s['t_ignition']:.4g} s after "
                      f"the wave's 1 % point; ignited mass fraction "
                      f"{s['ignited_mass_fraction']:.3g}")
            elif s["ignited"]:
                print(f"  ignition ({s['kinetics']}): criterion "
                      f"{s['ignition_criterion']} >= {s['ignition_threshold']:g} met at t = "
                      f"{s['t_ignition']:.4g} s after the wave's 1 % point, xi = "
                      f"{s['xi_ignition'] * 1e3:.4f} mm, r = {s['r_ignition'] * 1e6:.3f} um "
                      f"from the contact (in the {s['ignition_in']}); the march stops there")
            else:
                print(f"  no ignition ({s['kinetics']}): largest reacted fraction "
                      f"{s['reacted_max']:.3g}" + (f" after a dwell of {s['dwell']:g} s"
                                                   if s.get("dwell") else ""))
        print(f"  wrote {Path(args.out)}/: {', '.join(names)}")


def figure_formats(args) -> tuple[str, ...]:
    return ("png", "pdf") if args.pdf else ("png",)


def rows_csv(rows) -> str:
    keys = ["label", "nr", "ndofs", "T_peak", "xi_T_peak", "liquid_fraction_max",
            "energy_error_max", "seconds", "steps", "refine"]
    units = {"T_peak": "K", "xi_T_peak": "m", "seconds": "s"}
    head = ",".join(f"{k} [{units[k]}]" if k in units else k for k in keys)
    lines = [head]
    for r in rows:
        lines.append(",".join(str(getattr(r, k)) if isinstance(getattr(r, k), (str, int))
                              else f"{getattr(r, k):.10g}" for k in keys))
    return "\n".join(lines) + "\n"


def given_settings(config: str | None, sets: list[str]) -> set[str]:
    """The sections and section.key names that --config or --set set explicitly."""
    given: set[str] = set()
    keys = [s.split("=", 1)[0].strip() for s in sets]
    if config:
        from ..config import tomllib

        try:
            with open(config, "rb") as f:
                data = tomllib.load(f)
        except (OSError, ValueError):
            data = {}       # load_config has read it already; its errors are its own
        for sec, table in data.items():
            if isinstance(table, dict):
                keys += [f"{sec}.{k}" for k in table]
    for k in keys:
        given.add(k)
        given.add(k.split(".", 1)[0])
    return given


def float_list(text: str, name: str) -> list[float]:
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} = {text!r}: give numbers separated by commas") from None
    if not vals:
        raise InputError(f"{name}: give at least one value")
    return vals


def quiet_dask(args: argparse.Namespace) -> None:
    """Keep Dask's own logging off stderr (unless --debug): when a scheduler dies,
    distributed logs an asyncio CancelledError traceback (~30 lines) before the sweep
    reports the lost cases itself, in one paragraph."""
    import logging

    if not getattr(args, "debug", False):
        import dask.distributed  # noqa: F401 (configures its loggers; then override them)

        roots = ("distributed", "asyncio", "tornado")
        names = [n for n in logging.root.manager.loggerDict
                 if n.split(".")[0] in roots] + list(roots)
        for name in names:
            logging.getLogger(name).setLevel(logging.CRITICAL)


def executor_from_args(args: argparse.Namespace):
    """(executor, client): a Dask client's executor, or the local worker count."""
    if getattr(args, "scheduler", None):
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask: pip install 'femhotspot[dask]'") from None
        try:
            quiet_dask(args)
            client = Client(args.scheduler, timeout="20s")
        except Exception as exc:  # noqa: BLE001 - dask raises many kinds
            raise InputError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
        return client.get_executor(), client
    if args.workers < 1:
        raise InputError(f"--workers {args.workers}: give 1 or more")
    return (None if args.workers == 1 else args.workers), None
