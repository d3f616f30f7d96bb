"""The ``femhotspot`` command.

Exit status: 0 success, 2 bad input, 3 numerical failure (of the model), 4 sweep cases
lost to an infrastructure failure (a killed worker, a lost Dask scheduler: rerun to
retry them), 130 interrupted, 143 terminated; each failure prints one line on stderr
and no traceback (``--debug`` shows it).  This is the only module
that turns exceptions into exit codes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import (
    EnergyLedgerWarning,
    InputError,
    NumericalError,
    RefinementWarning,
    SweepLostError,
)

__all__ = ["main"]

EXIT_OK, EXIT_INPUT, EXIT_NUMERICAL, EXIT_LOST = 0, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        # the report adds "femhotspot: error: "; a subcommand's parser names itself
        # ("endstate: ..."), the top-level one does not repeat the program's name
        sub = self.prog[len("femhotspot"):].strip() if self.prog.startswith("femhotspot") \
            else self.prog
        raise InputError(f"{sub + ': ' if sub else ''}{message} (see {self.prog} --help)")


class _Formatter(argparse.HelpFormatter):
    """--help shows each option's default, unless its help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (action.option_strings and "default" not in text.lower()
                and default not in (None, False, argparse.SUPPRESS, [])
                and not isinstance(action, argparse._HelpAction)):
            text += " (default: %(default)s)"
        return text


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    return value


def _print_json(data: dict, units: dict | None = None) -> None:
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

    from .io import json_default

    print(json.dumps(clean(data), default=json_default, indent=2))


# ------------------------------------------------------------------ commands
def _cmd_endstate(args: argparse.Namespace) -> int:
    from . import HMX, end_state, load_material

    material = load_material(args.material) if args.material else HMX
    es = end_state(D=args.D, up=args.up, phi0=args.phi0, material=material)
    if args.json:
        from .steady.endstate import ENDSTATE_UNITS

        _print_json(es.as_dict(), ENDSTATE_UNITS)
        return EXIT_OK
    print(f"end state of a steady compaction wave, phi0 = {es.phi0:g}")
    print(f"  D        = {es.D:12.4f} m/s   ({'supersonic' if es.supersonic else 'subsonic'}; "
          f"Csonic = {es.Csonic:.2f} m/s)")
    print(f"  up       = {es.up:12.4f} m/s")
    print(f"  regime   = {es.regime}   (single-wave limit D_min = {es.D_min:.3f} m/s)")
    print(f"  phi      = {es.phi:12.7f}     phit = {es.phit:.7f}")
    print(f"  rhos     = {es.rhos:12.4f} kg/m3")
    print(f"  Ps       = {es.Ps * 1e-6:12.4f} MPa   P = {es.P * 1e-6:.4f} MPa")
    print(f"  T_bulk   = {es.T_bulk:12.4f} K")
    if es.precursor is not None:
        pr, pl = es.precursor, es.plastic
        print(f"  two waves: precursor D = {pr.D:.3f} m/s to the yield state (phi = "
              f"{pr.phi:.6f}, u = {pr.u:.3f} m/s, Ps = {pr.Ps * 1e-6:.3f} MPa),")
        print(f"             plastic wave D = {pl.D:.3f} m/s to phi = {pl.phi:.6f}, "
              f"u = {pl.u:.3f} m/s")
    elif len(es.roots) > 1:
        print("  all roots (phi, branch, up):")
        for r in es.roots:
            print(f"    {r.phi:.9f}  {r.branch:8s}  {r.up:.4f} m/s")
    return EXIT_OK


def _cmd_hugoniot(args: argparse.Namespace) -> int:
    from . import HMX, hugoniot, load_material
    from .io import OutputFolder, write_csv

    material = load_material(args.material) if args.material else HMX
    out = OutputFolder(args.out, force=args.force)
    out.check()
    h = hugoniot(args.phi0, material, D_max=args.D_max, n=args.n)
    from .plot import hugoniot_figure

    with out as tmp:
        write_csv(tmp / "hugoniot.csv",
                  {"D": h.D, "up": h.up, "phi": h.phi, "phit": h.phit, "rhos": h.rhos,
                   "Ps": h.Ps, "P": h.P, "V": h.V, "T_bulk": h.T_bulk},
                  {"D": "m/s", "up": "m/s", "rhos": "kg/m3", "Ps": "Pa", "P": "Pa",
                   "V": "m3/kg", "T_bulk": "K"})
        write_csv(tmp / "hugoniot_solid.csv",
                  {"D": h.solid_D, "up": h.solid_up, "P": h.solid_P, "V": h.solid_V},
                  {"D": "m/s", "up": "m/s", "P": "Pa", "V": "m3/kg"})
        hugoniot_figure(h, tmp / "hugoniot.png")
    if not args.quiet:
        print(f"wrote {Path(args.out) / 'hugoniot.csv'}, hugoniot_solid.csv, hugoniot.png "
              f"(D_min = {h.D_min:.3f} m/s)")
    return EXIT_OK


# ------------------------------------------------------- shared run options
def _add_run_options(p: argparse.ArgumentParser, out_default: str | None) -> None:
    """The options every command that solves waves shares."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--D", type=_speed, metavar="SPEED", help="wave speed [m/s]")
    g.add_argument("--up", type=_speed, metavar="SPEED", help="piston speed [m/s]")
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


def _config(args: argparse.Namespace):
    """Defaults -> --config file -> --D/--up/--phi0/--omega -> --set overrides."""
    from .config import load_config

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
    from .checks import check_phi0, check_speed

    check_phi0(cfg.wave.phi0, cfg.material)
    for name in ("D", "up"):
        value = getattr(cfg.wave, name)
        if value is not None:
            check_speed(f"wave.{name}", value)
    return cfg


def _nr_list(text: str) -> list[int]:
    try:
        vals = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma list of integers") from None
    if not vals or any(v < 2 for v in vals):
        raise argparse.ArgumentTypeError(f"{text!r}: every nr must be an integer >= 2")
    return vals


def _companion(result, args=None):
    """The same wave with melting switched the other way (for the Figure 4.13 pair).

    This is a second solve; it is announced (unless --quiet or --json) so that nobody
    wonders where the time went, and ``--no-figures`` skips it.
    """
    import dataclasses

    from .steady.solve import solve

    cfg = result.config
    if args is not None and not (args.quiet or args.json):
        other = "off" if cfg.hotspot.melting else "on"
        print(f"femhotspot: solving the same wave with melting {other} for melting.png "
              "(the Figure 4.13 pair; --no-figures skips it)", file=sys.stderr)
    hs = dataclasses.replace(cfg.hotspot, melting=not cfg.hotspot.melting)
    return solve(dataclasses.replace(cfg, hotspot=hs))


def _r0_label(R0) -> str:
    """A grain radius [m] or a distribution, for a message: the radius the model takes
    and the diameter a bed is quoted by (R0 = 25e-6 is a 50 um grain)."""
    if hasattr(R0, "label"):
        return R0.label()
    return f"{1e6 * R0:.4g} um (radius; diameter {2e6 * R0:.4g} um)"


def _rc_text(s: dict) -> str:
    return f"rc_end {s['rc_end'] * 1e6:.4f} um, " if "rc_end" in s else ""


def _print_classes(s: dict) -> None:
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


def _finish(args, result, names: list[str]) -> None:
    if args.json:
        from .steady.result import SUMMARY_UNITS

        _print_json(result.summary(), SUMMARY_UNITS)
    elif not args.quiet:
        s = result.summary()
        if s.get("regime") == "two-wave":
            print(f"femhotspot: two waves, up = {s['up']:.4f} m/s: precursor D = "
                  f"{s['D_precursor']:.4f} m/s ({s['precursor_length'] * 1e3:.4f} mm) to the "
                  f"yield state (phi {s['phi_yield']:.5f}, u {s['u_yield']:.3f} m/s), then "
                  f"the plastic wave D = {s['D']:.4f} m/s, zone {s['zone_length'] * 1e3:.4f} "
                  f"mm (from 1 % of its phi rise), {_rc_text(s)}"
                  f"T_bulk_end {s['T_bulk_end']:.2f} K")
        else:
            print(f"femhotspot: D = {s['D']:.4f} m/s, up = {s['up']:.4f} m/s "
                  f"({'supersonic' if s['supersonic'] else 'subsonic'}"
                  f"{', elastic: no plastic work' if s.get('regime') == 'elastic' else ''}), "
                  f"zone {s['zone_length'] * 1e3:.4f} mm (from 1 % of the phi rise), "
                  f"{_rc_text(s)}T_bulk_end {s['T_bulk_end']:.2f} K")
        if "T_peak" in s:
            print(f"  hot spot: T_peak {s['T_peak']:.2f} K at xi = {s['xi_T_peak'] * 1e3:.4f} mm, "
                  f"liquid fraction {s['liquid_fraction_max']:.5f}, "
                  f"ledger error {s['energy_error_max']:.1e} (closes by construction: a "
                  "solver check; the physics check is the bulk's E_c + E_p = Cv dT)")
            if s.get("plateau_spread") is not None:
                print(f"  between the waves: a dwell on the plateau changes T_peak by at most "
                      f"{s['plateau_spread']:.2f} K (the grain's spread at the yield state)")
        if "classes" in s:
            _print_classes(s)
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


def _formats(args) -> tuple[str, ...]:
    return ("png", "pdf") if args.pdf else ("png",)


def _cmd_run(args: argparse.Namespace) -> int:
    from .io import OutputFolder, export_result
    from .steady.solve import solve

    cfg = _config(args)
    out = OutputFolder(args.out, force=args.force)
    out.check()
    result = solve(cfg, progress=not args.quiet)
    if cfg.grain.sizes is not None:
        from .io import export_bed

        # a bed of several grain sizes: a folder per class, no melting companion
        with out as tmp:
            names = export_bed(result, tmp, _formats(args), figures=not args.no_figures)
        _finish(args, result, names)
        return EXIT_OK
    companion = (_companion(result, args) if result.has_grain and not args.no_figures
                 else None)
    with out as tmp:
        names = export_result(result, tmp, _formats(args), companion,
                              figures=not args.no_figures)
    _finish(args, result, names)
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from .io import OutputFolder, export_bed, export_result
    from .steady.bed import BedResult, load_steady

    out = OutputFolder(args.out, force=args.force)
    result = load_steady(args.result)
    out.check()
    if isinstance(result, BedResult):
        with out as tmp:
            names = export_bed(result, tmp, _formats(args), figures=not args.no_figures)
        _finish(args, result, names)
        return EXIT_OK
    companion = (_companion(result, args) if result.has_grain and result.config is not None
                 and not args.no_figures else None)
    with out as tmp:
        names = export_result(result, tmp, _formats(args), companion,
                              figures=not args.no_figures)
    _finish(args, result, names)
    return EXIT_OK


#: The piston command's flags and the settings they set.
_PISTON_FLAGS = {"up": "wave.up", "phi0": "wave.phi0", "omega": "wave.omega",
                 "t_end": "piston.t_end", "omega_speed": "wave.omega_speed",
                 "mut": "wave.mut", "length": "piston.length", "ncells": "piston.ncells",
                 "right": "piston.right", "snapshots": "piston.snapshots",
                 "grain": "piston.grain", "nr": "piston.nr", "element": "hotspot.element",
                 "kinetics": "kinetics.preset", "rise": "piston.rise"}


def _piston_config(args: argparse.Namespace):
    """Defaults -> --config file -> the piston flags given -> --set overrides."""
    from .config import load_config

    flags = _PISTON_FLAGS
    extra = [f"{key}={getattr(args, name)!r}" for name, key in flags.items()
             if getattr(args, name) is not None]
    if args.no_melting:
        extra.append("hotspot.melting=false")
    if args.stop_at_ignition:
        extra.append("piston.stop_at_ignition=true")
    cfg = load_config(args.config, extra + list(args.overrides))
    if not cfg.piston.transient:
        raise InputError("piston: give the end time, --t-end SECONDS (or piston.t_end in "
                         "--config/--set)")
    return cfg


def _cmd_piston(args: argparse.Namespace) -> int:
    from .files import OutputFolder, atomic_write_text
    from .io import export_piston
    from .transient import solve_piston_config

    if args.up is not None and args.up_table is not None:
        raise InputError("piston: give one of --up SPEED [m/s] and --up-table FILE.csv "
                         "(columns t [s], up [m/s]), not both")
    cfg = _piston_config(args)
    up = None
    if args.up_table is not None:
        from .studies.quasistatic import read_csv_columns

        cols = read_csv_columns(args.up_table)
        columns = list(cols)
        if len(columns) != 2:
            raise InputError(f"{args.up_table!r} has {len(columns)} column(s) "
                             f"({', '.join(columns)}); an up table has exactly two, t [s] "
                             "and up [m/s]")
        import numpy as np

        # the header names the columns: "up, t" is read as such, not by position
        if set(columns) == {"t", "up"}:
            columns = ["t", "up"]
        up = np.column_stack([cols[columns[0]], cols[columns[1]]])
        # the table goes into the configuration, so that config.toml reruns this run
        cfg = dataclasses.replace(cfg, piston=dataclasses.replace(
            cfg.piston, up_table=tuple(map(tuple, up.tolist()))))
    elif cfg.wave.up is None and cfg.piston.up_table is None:
        raise InputError("piston: give exactly one of --up SPEED [m/s] and --up-table "
                         "FILE.csv (columns t [s], up [m/s]), or wave.up (or "
                         "piston.up_table) in --config/--set")
    out = OutputFolder(args.out, force=args.force)
    out.check()
    r = solve_piston_config(cfg, up=up, progress=not args.quiet)
    s = r.summary()
    settings = {k: v for k, v in vars(args).items() if k not in ("func",)}
    # the flags as they ran: a --set or --config that overrides a flag wins in the run,
    # and piston.json must not contradict config.toml (it kept --right wall while free
    # ran); what was typed is kept apart
    settings["given"] = {k: settings[k] for k in _PISTON_FLAGS if settings.get(k) is not None}
    for name, key in _PISTON_FLAGS.items():
        sec, field_name = key.split(".")
        section = getattr(cfg, sec, None)
        if key == "kinetics.preset":
            settings[name] = cfg.kinetics.name
        elif section is not None and hasattr(section, field_name):
            settings[name] = getattr(section, field_name)
    with out as tmp:
        names = export_piston(r, tmp, cfg, netcdf=args.netcdf)
        atomic_write_text(tmp / "piston.json", json.dumps(settings, indent=2,
                                                          default=str) + "\n")
    if args.json:
        from .transient.result import PISTON_UNITS

        _print_json(s, PISTON_UNITS)
    elif not args.quiet:
        tp = f", T_peak {s['T_peak']:.1f} K" if s["T_peak"] is not None else ""
        if s.get("T_peak_note"):
            tp = ", no settled hot spot yet (see T_peak_note)"
        ws = (f"wave speed {s['wave_speed']:.2f} m/s" if s["wave_speed"] is not None
              else "no driven wave (the piston is at rest at the end)")
        if s["precursor_speed"] is not None:
            ws += f", precursor {s['precursor_speed']:.2f} m/s"
        print(f"femhotspot piston: {ws}, plateau phi "
              f"{s['phi_plateau']:.5f}, Ps {s['Ps_plateau'] * 1e-6:.2f} MPa{tp}; energy "
              f"error {s['energy_error']:.1e}; {s['ncells']} cells, {s['steps']} steps")
        if "ignited" in s:
            if s["ignited"]:
                print(f"  ignited at t = {1e6 * s['t_ignition']:.4g} us, in the parcel that "
                      f"started {1e3 * s['x_ignition']:.4g} mm from the piston"
                      + ("; the run stopped there (--stop-at-ignition)"
                         if r.info.get("stopped_at_ignition") else ""))
            elif s["ignited"] is None:
                print(f"  ignition unknown: {s['ignition_note']}")
            else:
                print(f"  not ignited by t = {1e6 * r.t[-1]:.4g} us (reacted_max "
                      f"{s['reacted_max']:.3g})")
            for key in ("T_peak_note", "ignition_delay_note"):
                if s.get(key):
                    print(f"  note: {s[key]}")
        if s["reached_right"]:
            print("  note: the disturbance reached the right end of the bed (use a longer "
                  "--length for an open bed)")
        for note in r.steady_check(cfg.material):
            print(f"  note: {note}")
        print(f"  wrote {Path(args.out)}/: {', '.join(names + ['piston.json'])}")
    return EXIT_OK


SWEEP_AXES = ("up", "D", "phi0", "omega", "muc", "R0", "d50")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .config import load_config
    from .studies.sweep import make_cases, parse_axis, sweep

    axes: dict = {}
    for name in SWEEP_AXES:
        text = getattr(args, f"ax_{name}")
        if text is not None:
            axes[name] = parse_axis(text)
    for item in args.axis:
        if "=" not in item:
            raise InputError(f"--axis {item!r} must look like section.key=VALUES")
        k, v = item.split("=", 1)
        axes[k.strip()] = parse_axis(v)
    if not axes:
        raise InputError("sweep: give at least one axis (--up, --D, --phi0, --omega, --muc, "
                         "--R0, --d50 or --axis section.key=VALUES)")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: give a number of worker processes >= 1 "
                         "(1 runs the cases one after another)")
    if not (args.stall_timeout > 0):
        raise InputError(f"--stall-timeout {args.stall_timeout}: give seconds > 0")
    base = load_config(args.config, list(args.overrides))
    cases = make_cases(axes, base, args.zip)      # validates every case before any work
    executor, client = None, None
    if args.scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask: pip install 'femhotspot[dask]'") from None
        try:
            _quiet_dask(args)
            client = Client(args.scheduler, timeout="20s")
        except OSError as exc:
            raise InputError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
        executor = client.get_executor()
    elif args.workers and args.workers > 1:
        executor = args.workers
    root = Path(args.out)
    try:
        res = sweep(axes, base, executor=executor, zip=args.zip, folder=root,
                    progress=not args.quiet, stall_timeout=args.stall_timeout,
                    force=args.force)
    except SweepLostError as exc:
        # reported below with the rows, like a partly lost sweep (exit status 4)
        res = exc.result
    finally:
        if client is not None:
            client.close()
    res.to_csv(root / "summary.csv")
    results = {}
    if "omega" in axes:
        from .steady.result import WaveResult

        for c in cases:
            p = root / c.folder_name / "result.npz"
            if p.exists():
                results[c.folder_name] = WaveResult.load(p)
    from .plot import sweep_figures

    figs = sweep_figures(res.rows(), res.axis_columns(), root, results,
                         units=res.axis_units())
    rows = res.rows()
    if args.json:
        _print_json({"rows": rows})
    elif not args.quiet:
        reused = sum(1 for r in res.records.values() if r.get("reused"))
        print(f"sweep: {len(cases)} cases ({reused} reused), {len(res.failed)} failed; wrote "
              f"{root}/summary.csv, {', '.join(figs)}")
    if res.lost:
        c = res.lost[0]
        print(f"femhotspot: {len(res.lost)} of {len(cases)} sweep cases were lost to an "
              f"infrastructure failure (not the model's): first {c.folder_name}: "
              f"{res.records[c.key].get('error', '')}. Rerun the same command to retry "
              "them; finished cases are kept", file=sys.stderr)
        return EXIT_LOST
    if res.model_failures:
        bad = [(c, res.records[c.key]) for c in res.model_failures]
        numerical = any("InputError" not in r.get("error", "") for _, r in bad)
        c, r = bad[0]
        msg = (f"{len(bad)} of {len(cases)} sweep cases failed (see {root}/summary.csv); "
               f"first: {c.folder_name}: {r.get('error', 'unknown')}")
        if numerical:
            raise NumericalError(msg)
        raise InputError(msg)
    return EXIT_OK


def _fit_spec(items: list[str]) -> dict:
    """--fit NAME[=LO:HI][,NAME...] (repeatable) -> {name: (lo, hi) or None}."""
    out: dict = {}
    for item in items:
        for part in (t.strip() for t in item.split(",")):
            if not part:
                continue
            name, _, rng = part.partition("=")
            bounds = None
            if rng:
                lo, sep, hi = rng.partition(":")
                try:
                    bounds = (float(lo), float(hi))
                except ValueError:
                    raise InputError(f"--fit {part!r}: bounds must look like NAME=LO:HI, "
                                     "e.g. compaction.sigma0=1e6:2e7") from None
                if not sep:
                    raise InputError(f"--fit {part!r}: bounds must look like NAME=LO:HI")
            out[name.strip()] = bounds
    if not out:
        raise InputError("calibrate: name the parameters to fit, e.g. --fit "
                         "compaction.sigma0,compaction.muc")
    return out


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from .config import load_config
    from .files import OutputFolder
    from .studies.calibrate import calibrate, read_observations

    fit = _fit_spec(args.fit)
    read_observations(args.data)             # a bad file fails before the folder is made
    base = load_config(args.config, list(args.overrides))
    out = OutputFolder(args.out, force=args.force)
    out.check()
    executor, client = _executor_from_args(args)
    try:
        res = calibrate(args.data, fit, base=base, executor=executor,
                        progress=not args.quiet and not args.json,
                        posterior=args.posterior or 0, walkers=args.walkers_mcmc,
                        burn=args.burn, seed=args.seed)
    finally:
        if client is not None:
            client.close()
    with out as tmp:
        names = res.save(tmp)
    if args.json:
        _print_json(res.summary())
    elif not args.quiet:
        print(repr(res))
        print(f"  wrote {Path(args.out)}/: {', '.join(names)} (femhotspot run --config "
              f"{args.out}/calibrated.toml runs the calibrated model)")
    return EXIT_OK


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from .config import load_config
    from .files import OutputFolder
    from .studies.sensitivity import parse_distribution, sensitivity

    dists = {}
    for item in args.param:
        name, sep, spec = item.partition("=")
        if not sep:
            raise InputError(f"--param {item!r} must look like NAME=KIND:A:B, e.g. "
                             "compaction.sigma0=uniform:3e6:8e6")
        dists[name.strip()] = parse_distribution(name.strip(), spec.strip())
    base = load_config(args.config, list(args.overrides))
    out = OutputFolder(args.out, force=args.force)
    out.check()
    executor, client = _executor_from_args(args)
    try:
        res = sensitivity(base, dists, args.output, n=args.n, method=args.method,
                          samples=args.samples, executor=executor, seed=args.seed,
                          progress=not args.quiet)
    finally:
        if client is not None:
            client.close()
    with out as tmp:
        names = res.save(tmp)
    if args.json:
        _print_json(res.summary())
    elif not args.quiet:
        print(repr(res))
        print(f"  wrote {Path(args.out)}/: {', '.join(names)}")
    return EXIT_OK


def _cmd_fit_quasistatic(args: argparse.Namespace) -> int:
    import dataclasses

    import tomli_w

    from .io import OutputFolder, atomic_write_text, write_csv
    from .studies import quasistatic as qs

    cols = qs.read_csv_columns(args.data)
    out = OutputFolder(args.out, force=args.force)
    if {"phi", "beta"} <= set(cols):
        phi, beta = cols["phi"], cols["beta"]
    elif {"applied_load", "transmitted_load", "height"} <= set(cols):
        if args.mass is None or args.bore is None:
            raise InputError("raw load data need --mass [kg] and --bore [m] (and --rhos)")
        red = qs.reduce_loads(cols["applied_load"], cols["transmitted_load"],
                              cols["height"], args.mass, args.bore, args.rhos)
        phi, beta = red.phi, red.beta
    else:
        raise InputError(f"{args.data}: need columns phi,beta [Pa] or "
                         "applied_load,transmitted_load,height [N, N, m]; found "
                         f"{', '.join(cols)}")
    out.check()
    noload = None
    fp, cf = args.fp, args.cf
    if "phit" in cols:
        nl = qs.fit_no_load(phi, cols["phit"])
        noload = ((phi, cols["phit"]), nl)
        fp = nl.fp if fp is None else fp
        cf = nl.cf if cf is None else cf
    from .material.params import HMX

    fp = HMX.compaction.fp if fp is None else fp
    cf = HMX.compaction.cf if cf is None else cf
    fit = qs.fit_intergranular_stress(phi, beta, fp=fp, cf=cf)
    from .plot import quasistatic_figure

    with out as tmp:
        atomic_write_text(tmp / "fit.json", json.dumps(dataclasses.asdict(fit), indent=2)
                          + "\n")
        comp = dataclasses.asdict(fit.compaction())
        atomic_write_text(tmp / "compaction.toml",
                          "# fitted by femhotspot fit-quasistatic; use with "
                          "femhotspot run --config compaction.toml\n"
                          + tomli_w.dumps({"compaction": comp}))
        write_csv(tmp / "reduced.csv", {"phi": phi, "beta": beta}, {"beta": "Pa"})
        quasistatic_figure(phi, beta, fit, tmp / "fit.png", noload)
    if args.json:
        _print_json(dataclasses.asdict(fit))
    elif not args.quiet:
        print(f"sigma0 = {fit.sigma0 * 1e-6:.4f} +- {fit.stderr_sigma0 * 1e-6:.4f} MPa, "
              f"kappa = {fit.kappa:.5f} +- {fit.stderr_kappa:.5f}  (fp = {fit.fp:.4f}, "
              f"cf = {fit.cf:.4f}, {fit.n} points, rms log residual {fit.rms_log:.3f})")
        print(f"wrote {Path(args.out)}/fit.json, compaction.toml, reduced.csv, fit.png")
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    from .io import OutputFolder, atomic_write_text
    from .studies import compare as cmpmod

    cfg = _config(args)
    out = OutputFolder(args.out, force=args.force)
    out.check()
    rows = cmpmod.compare(cfg, args.nr, progress=not args.quiet,
                          time_refinement=args.time)
    text = cmpmod.table(rows)
    conv = cmpmod.convergence(rows)
    from .plot import convergence_figure

    with out as tmp:
        atomic_write_text(tmp / "compare.csv", _rows_csv(rows))
        atomic_write_text(tmp / "compare.txt", text + "\n")
        from .config import save_config

        save_config(cfg, tmp / "config.toml")
        w = cfg.wave
        name = f"D = {w.D} m/s" if w.D is not None else f"up = {w.up} m/s"
        convergence_figure(conv, tmp / "convergence.png", f"grain models, {name}")
    if args.json:
        _print_json({"rows": [r.__dict__ for r in rows],
                     "convergence": {k: c.__dict__ for k, c in conv.items()}})
    elif not args.quiet:
        print(text)
        print(f"wrote {Path(args.out)}/compare.csv, compare.txt, convergence.png, config.toml")
    return EXIT_OK


def _rows_csv(rows) -> str:
    keys = ["label", "nr", "ndofs", "T_peak", "xi_T_peak", "liquid_fraction_max",
            "energy_error_max", "seconds", "steps", "refine"]
    units = {"T_peak": "K", "xi_T_peak": "m", "seconds": "s"}
    head = ",".join(f"{k} [{units[k]}]" if k in units else k for k in keys)
    lines = [head]
    for r in rows:
        lines.append(",".join(str(getattr(r, k)) if isinstance(getattr(r, k), (str, int))
                              else f"{getattr(r, k):.10g}" for k in keys))
    return "\n".join(lines) + "\n"


# -------------------------------------------------------------------- parser
def _add_endstate_command(sub) -> None:
    """The ``femhotspot endstate`` command's options."""
    e = sub.add_parser("endstate", help="end state for a wave speed D or piston speed up")
    g = e.add_mutually_exclusive_group(required=True)
    g.add_argument("--D", type=_speed, metavar="SPEED", help="wave speed [m/s]")
    g.add_argument("--up", type=_speed, metavar="SPEED", help="piston speed [m/s]")
    e.add_argument("--phi0", type=float, default=0.81, help="initial solid volume fraction")
    e.add_argument("--material", metavar="FILE.toml", help="material TOML (default HMX)")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=_cmd_endstate)


def _add_hugoniot_command(sub) -> None:
    """The ``femhotspot hugoniot`` command's options."""
    h = sub.add_parser("hugoniot", help="Hugoniot loci (P-V and D-up planes): CSV and PNG")
    h.add_argument("--phi0", type=float, default=0.81, help="initial solid volume fraction")
    h.add_argument("--out", required=True, metavar="DIR", help="output folder")
    h.add_argument("--D-max", type=float, default=5000.0, help="largest wave speed [m/s]")
    h.add_argument("--n", type=int, default=60, help="number of wave speeds")
    h.add_argument("--material", metavar="FILE.toml", help="material TOML (default HMX)")
    h.add_argument("--force", action="store_true", help="replace an existing folder")
    h.add_argument("--quiet", action="store_true", help="print nothing on success")
    h.set_defaults(func=_cmd_hugoniot)


def _add_run_command(sub) -> None:
    """The ``femhotspot run`` command's options."""
    r = sub.add_parser("run", help="solve a wave and its hot spots; write results, "
                                   "ParaView files and figures (the main job)")
    _add_run_options(r, "femhotspot-run")
    r.add_argument("--pdf", action="store_true", help="figures as PDF too")
    r.add_argument("--no-figures", action="store_true", help="skip the figures")
    r.set_defaults(func=_cmd_run)


def _add_export_command(sub) -> None:
    """The ``femhotspot export`` command's options."""
    x = sub.add_parser("export", help="re-export a saved result.npz")
    x.add_argument("result", metavar="RESULT.npz")
    x.add_argument("--out", required=True, metavar="DIR", help="output folder")
    x.add_argument("--force", action="store_true", help="replace an existing output folder")
    x.add_argument("--pdf", action="store_true", help="figures as PDF too")
    x.add_argument("--no-figures", action="store_true", help="skip the figures")
    x.add_argument("--json", action="store_true", help="print the summary as JSON")
    x.add_argument("--quiet", action="store_true", help="print nothing on success")
    x.set_defaults(func=_cmd_export)


def _add_piston_command(sub) -> None:
    """The ``femhotspot piston`` command's options."""
    pp = sub.add_parser("piston", help="transient: a piston history driven into the bed "
                                       "(any speed, incl. below the steady limit, where "
                                       "Omega needs --omega-speed, or give --mut)")
    pp.add_argument("--up", type=_speed, metavar="SPEED", help="constant piston speed [m/s]")
    pp.add_argument("--up-table", metavar="FILE.csv",
                    help="piston history: CSV with columns t [s], up [m/s]")
    pp.add_argument("--t-end", type=float, metavar="SECONDS",
                    help="end time [s] (piston.t_end)")
    pp.add_argument("--phi0", type=float, help="initial solid volume fraction (0.81)")
    pp.add_argument("--omega", type=float, help="Omega [-] (1e4; with --omega-speed)")
    pp.add_argument("--omega-speed", type=float, metavar="D",
                    help="the wave speed [m/s] Omega refers to (default: the steady wave's)")
    pp.add_argument("--mut", type=float, help="no-load relaxation time [s] (instead of Omega)")
    pp.add_argument("--length", type=float, help="bed length [m]")
    pp.add_argument("--ncells", type=int, help="cells (default 10 per compaction length)")
    pp.add_argument("--right", help="right end: open (default), wall, free, traction:P [Pa], "
                    "velocity:U [m/s] or impedance:Z [Pa s/m]")
    pp.add_argument("--snapshots", type=int, help="stored snapshots (200)")
    pp.add_argument("--netcdf", action="store_true",
                    help="also write the history as piston.nc (NetCDF-4 with h5netcdf, "
                         "else NetCDF-3; needs xarray)")
    pp.add_argument("--grain", choices=("none", "fem", "fd"),
                    help="a hot spot in every cell (none)")
    pp.add_argument("--nr", type=int, help="radial cells of each sphere (50)")
    pp.add_argument("--element", choices=("P1", "P2"), help="element (P1)")
    pp.add_argument("--no-melting", action="store_true", help="no melting in the grains")
    pp.add_argument("--kinetics", metavar="PRESET",
                    help="reacting grains (a preset of femhotspot.KINETICS, e.g. henson)")
    pp.add_argument("--rise", type=float, metavar="SECONDS",
                    help="smooth rise time of the piston to --up [s] (default 0: impulsive; "
                         "its wall heating can ignite the first parcels early)")
    pp.add_argument("--stop-at-ignition", action="store_true",
                    help="end a reacting run at the first snapshot after a developed "
                         "parcel ignites (one that started beyond start_length, the "
                         "start-up region); the piston-face cells, which the impulsive "
                         "start ignites earlier (t_ignition_all), do not stop it")
    pp.add_argument("--config", metavar="FILE.toml",
                    help="configuration (TOML; [piston], [wave], material sections)")
    pp.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    dest="overrides", help="override one setting (repeatable), applied last")
    pp.add_argument("--out", default="femhotspot-piston", metavar="DIR", help="output folder")
    pp.add_argument("--force", action="store_true", help="replace an existing output folder")
    pp.add_argument("--json", action="store_true", help="print the summary as JSON")
    pp.add_argument("--quiet", action="store_true", help="no progress bar, no messages")
    pp.set_defaults(func=_cmd_piston)


def _add_sweep_command(sub) -> None:
    """The ``femhotspot sweep`` command's options."""
    w = sub.add_parser("sweep", help="parametric sweep (Figures 4.14-4.17); resumable")
    what = {"R0": "grain radius", "d50": "grain diameter (R0 = d50 / 2)"}
    for name, unit in zip(SWEEP_AXES, ("m/s", "m/s", "-", "-", "kg/(m s)", "m", "m")):
        w.add_argument(f"--{name}", dest=f"ax_{name}", metavar="VALUES",
                       help=f"{what.get(name, name)} [{unit}]: a,b,c or START:STOP:COUNT")
    w.add_argument("--axis", action="append", default=[], metavar="SECTION.KEY=VALUES",
                   help="any other setting as an axis (repeatable)")
    w.add_argument("--zip", action="store_true", help="take the axes side by side")
    g = w.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=1, help="local worker processes")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a Dask scheduler")
    w.add_argument("--config", metavar="FILE.toml", help="base configuration (TOML)")
    w.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   dest="overrides", help="override one base setting (repeatable)")
    w.add_argument("--out", required=True, metavar="DIR", help="sweep folder (resumable)")
    w.add_argument("--force", action="store_true",
                   help="use a folder that holds something else")
    w.add_argument("--json", action="store_true", help="print the rows as JSON")
    w.add_argument("--quiet", action="store_true", help="no progress bar, no messages")
    w.add_argument("--stall-timeout", type=float, default=3600.0, metavar="SECONDS",
                   help="with --workers/--scheduler: give up on the pending cases if none "
                        "finishes for this long (default 3600; they are retried on rerun)")
    w.set_defaults(func=_cmd_sweep)


def _add_fit_quasistatic_command(sub) -> None:
    """The ``femhotspot fit-quasistatic`` command's options."""
    q = sub.add_parser("fit-quasistatic",
                       help="fit sigma0, kappa (and fp, cf) to quasi-static compaction data")
    q.add_argument("data", metavar="DATA.csv",
                   help="columns phi,beta [Pa] (optional phit) or applied_load,"
                        "transmitted_load,height [N, N, m]")
    q.add_argument("--fp", type=float, help="free-pour fraction (default: fit or HMX)")
    q.add_argument("--cf", type=float, help="slope of f(phi) (default: fit or HMX)")
    q.add_argument("--mass", type=float, help="sample mass [kg] (raw loads)")
    q.add_argument("--bore", type=float, help="bore diameter [m] (raw loads)")
    q.add_argument("--rhos", type=float, default=1903.0, help="solid density [kg/m3]")
    q.add_argument("--out", default="femhotspot-fit", metavar="DIR", help="output folder")
    q.add_argument("--force", action="store_true", help="replace an existing output folder")
    q.add_argument("--json", action="store_true", help="print the fit as JSON")
    q.add_argument("--quiet", action="store_true", help="print nothing on success")
    q.set_defaults(func=_cmd_fit_quasistatic)


def _add_calibrate_command(sub) -> None:
    """The ``femhotspot calibrate`` command's options."""
    cb = sub.add_parser("calibrate",
                        help="fit model parameters to measured wave speeds, end states, "
                             "zone lengths or quasi-static stresses, with error bars")
    cb.add_argument("data", metavar="DATA.csv",
                    help="rows: controls (up [m/s], phi0, any section.key) and observed "
                         "D [m/s], phi_end, Ps_end [Pa], zone_length [m] (or phi with beta "
                         "[Pa], quasi-static), each with an optional sigma_<name>")
    cb.add_argument("--fit", action="append", required=True, metavar="NAME[=LO:HI],...",
                    help="parameters to fit, e.g. compaction.sigma0,compaction.muc "
                         "(default bounds: the setting's allowed range)")
    gcb = cb.add_mutually_exclusive_group()
    gcb.add_argument("--workers", type=int, default=1,
                     help="local worker processes for the model runs of each Jacobian and "
                          "posterior step")
    gcb.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a Dask scheduler")
    cb.add_argument("--config", metavar="FILE.toml", help="base configuration (TOML)")
    cb.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    dest="overrides", help="override one setting of the base (repeatable)")
    cb.add_argument("--out", default="femhotspot-calibration", metavar="DIR",
                    help="output folder")
    cb.add_argument("--posterior", type=int, metavar="N",
                    help="also sample the Bayesian posterior (emcee, the uq extra): N "
                         "samples, written to posterior.csv (sensitivity --samples takes it)")
    cb.add_argument("--walkers", dest="walkers_mcmc", type=int, metavar="W",
                    help="emcee ensemble size (default max(8, 4 x parameters))")
    cb.add_argument("--burn", type=int, default=200, help="posterior steps discarded first")
    cb.add_argument("--seed", type=int, default=0, help="seed of the posterior sampler")
    cb.add_argument("--force", action="store_true", help="replace an existing output folder")
    cb.add_argument("--json", action="store_true", help="print the result as JSON")
    cb.add_argument("--quiet", action="store_true", help="print nothing on success")
    cb.set_defaults(func=_cmd_calibrate)


def _add_sensitivity_command(sub) -> None:
    """The ``femhotspot sensitivity`` command's options."""
    sv = sub.add_parser("sensitivity",
                        help="which parameter moves an output: Sobol indices, Morris "
                             "effects or Monte Carlo spreads over parameter distributions")
    sv.add_argument("--samples", metavar="FILE.csv",
                    help="joint samples of some parameters, one column each (a calibration's "
                         "posterior.csv); with --method mc")
    sv.add_argument("--param", action="append", default=[], metavar="NAME=KIND:A:B",
                    help="a parameter and its distribution (repeatable): uniform:LO:HI, "
                         "normal:MEAN:SD, lognormal:MEDIAN:SIGMA_LOG")
    sv.add_argument("--output", default="T_peak", metavar="KEY[,KEY...]",
                    help="summary keys to analyse (T_peak, zone_length, D, ignited, ...), "
                         "or up_threshold: the critical piston speed of each sample (a "
                         "threshold search per sample; needs --set kinetics.preset=...)")
    sv.add_argument("--n", type=int, default=64,
                    help="base samples: Sobol n (a power of 2, n (d + 2) runs), Morris "
                         "trajectories, or Monte Carlo runs")
    sv.add_argument("--method", choices=("sobol", "morris", "mc"), default="sobol",
                    help="estimator")
    sv.add_argument("--seed", type=int, default=0, help="seed of the sampler")
    gsv = sv.add_mutually_exclusive_group()
    gsv.add_argument("--workers", type=int, default=1, help="local worker processes")
    gsv.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a Dask scheduler")
    sv.add_argument("--config", metavar="FILE.toml", help="base configuration (TOML)")
    sv.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    dest="overrides", help="override one setting of the base (repeatable)")
    sv.add_argument("--out", default="femhotspot-sensitivity", metavar="DIR",
                    help="output folder")
    sv.add_argument("--force", action="store_true", help="replace an existing output folder")
    sv.add_argument("--json", action="store_true", help="print the result as JSON")
    sv.add_argument("--quiet", action="store_true", help="print nothing on success")
    sv.set_defaults(func=_cmd_sensitivity)


def _add_ignition_threshold_command(sub) -> None:
    """The ``femhotspot ignition-threshold`` command's options."""
    it = sub.add_parser("ignition-threshold",
                        help="slowest piston whose steady wave (two waves below the "
                             "single-wave limit) ignites the hot spots, converged in the "
                             "grain grid (bisection on up; a map over phi0 and R0)")
    it.add_argument("--phi0", default="0.81", metavar="PHI[,PHI...]",
                    help="initial solid volume fraction(s)")
    it.add_argument("--R0", metavar="R[,R...]", help="grain radius/radii [m]")
    it.add_argument("--d50", metavar="D[,D...]",
                    help="grain diameter(s) [m], as a bed is quoted ('a 100 um bed': "
                         "--d50 100e-6, the same as --R0 50e-6)")
    it.add_argument("--kinetics", metavar="PRESET",
                    help="kinetics preset (default henson; see femhotspot.KINETICS)")
    it.add_argument("--dwell", type=float, metavar="SECONDS",
                    help="continue the grains after the zone for this long [s]")
    it.add_argument("--up-min", type=float, default=None, metavar="SPEED",
                    help="lower end of the search [m/s] (default: just above the yield "
                         "state's particle speed, 14.4 m/s at phi0 = 0.81)")
    it.add_argument("--no-grid-check", action="store_true",
                    help="one grain grid only (hotspot.nr), no convergence check")
    it.add_argument("--max-nr", type=int, default=400,
                    help="finest grain grid of the convergence check (default 400)")
    it.add_argument("--up-max", type=float, default=2000.0, metavar="SPEED",
                    help="upper end of the search [m/s] (default 2000)")
    it.add_argument("--rtol", type=float, default=0.01,
                    help="relative bracket width to stop at (default 0.01)")
    g2 = it.add_mutually_exclusive_group()
    g2.add_argument("--workers", type=int, default=1, help="local worker processes "
                    "(each round probes that many speeds)")
    g2.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a Dask scheduler")
    it.add_argument("--config", metavar="FILE.toml", help="base configuration (TOML)")
    it.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    dest="overrides", help="override one setting (repeatable)")
    it.add_argument("--out", default="femhotspot-threshold", metavar="DIR",
                    help="output folder")
    it.add_argument("--force", action="store_true", help="replace an existing output folder")
    it.add_argument("--json", action="store_true", help="print the rows as JSON")
    it.add_argument("--quiet", action="store_true", help="no messages")
    it.set_defaults(func=_cmd_ignition_threshold)


def _add_presets_command(sub) -> None:
    """The ``femhotspot presets`` command's options."""
    ps = sub.add_parser("presets", help="list the material, kinetics and heat-capacity "
                        "presets, with their values and sources")
    ps.add_argument("--json", action="store_true", help="print one JSON object")
    ps.set_defaults(func=_cmd_presets)


def _add_compare_command(sub) -> None:
    """The ``femhotspot compare`` command's options."""
    c = sub.add_parser("compare", help="FE P1, FE P2 and FD on refined radial grids")
    _add_run_options(c, "femhotspot-compare")
    c.add_argument("--nr", type=_nr_list, default=[25, 50, 100, 200, 400],
                   metavar="N,N,...", help="radial cell counts (default 25,50,100,200,400)")
    c.add_argument("--time", choices=("with-space", "fixed"), default="with-space",
                   help="refine the march steps with the grid (default) or keep them fixed")
    c.set_defaults(func=_cmd_compare)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``femhotspot`` command."""
    from ._version import __version__

    p = _Parser(prog="femhotspot",
                description="Steady compaction waves and grain-contact hot spots in "
                            "granular HMX.")
    p.add_argument("--version", action="version", version=f"femhotspot {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add = sub.add_parser

    def add_parser(name, **kw):
        # the one-line help of the command list is also the command's own description
        kw.setdefault("description", kw.get("help", "").rstrip(".") + ".")
        return _add(name, parents=[common], formatter_class=_Formatter, **kw)

    sub.add_parser = add_parser

    # one function per command, in the order of the command list
    for add in (_add_endstate_command,
                _add_hugoniot_command,
                _add_run_command,
                _add_export_command,
                _add_piston_command,
                _add_sweep_command,
                _add_fit_quasistatic_command,
                _add_calibrate_command,
                _add_sensitivity_command,
                _add_ignition_threshold_command,
                _add_presets_command,
                _add_compare_command):
        add(sub)
    return p


def _cmd_presets(args: argparse.Namespace) -> int:
    """The names a configuration or an option can take, and where their values come
    from (``kinetics.preset``, ``--kinetics``, ``material``, ``hotspot.heat_capacity``)."""
    from .grain.enthalpy import HEAT_CAPACITIES
    from .material.kinetics import KINETICS, SOURCES
    from .material.params import MATERIALS

    kin = {name: {**dataclasses.asdict(k), "sources": SOURCES.get(name, {})}
           for name, k in KINETICS.items()}
    hcs = {name: (None if h is None else {**dataclasses.asdict(h)})
           for name, h in HEAT_CAPACITIES.items()}
    mats = {name: {sec: dataclasses.asdict(getattr(m, sec))
                   for sec in ("solid", "compaction", "grain")}
            for name, m in MATERIALS.items()}
    if args.json:
        _print_json({"materials": mats, "kinetics": kin, "heat_capacities": hcs})
        return EXIT_OK
    print("materials (material = NAME, or a TOML file):")
    for name, m in MATERIALS.items():
        g = m.grain
        print(f"  {name}: {type(m.solid).__name__} (rhos0 {m.solid.rhos0:g} kg/m3), "
              f"sigma0 {m.compaction.sigma0:g} Pa, R0 {_r0_label(g.R0)}, Tm {g.Tm:g} K; the "
              "thesis' Table 4.1 and appendices")
    print("kinetics (--kinetics NAME, kinetics.preset = NAME):")
    for name, k in KINETICS.items():
        src = SOURCES.get(name, {})
        print(f"  {name}: Z {k.Z:.4g} 1/s, E {k.E:g} J/mol, Q {k.Q:g} J/kg, order "
              f"{k.order:g}; {src.get('Z', '')}")
        if src.get("Q") and src.get("Q") != src.get("Z"):
            print(f"      Q: {src['Q']}")
    print("grain heat capacity (hotspot.heat_capacity = NAME):")
    for name, h in HEAT_CAPACITIES.items():
        print(f"  {name}: " + ("solid.Cv, constant (the thesis)" if h is None else
                               f"Cv(T) = {h.scale:g} T^3 / ({h.a3:g} T^3 + {h.a2:g} T^2 + "
                               f"{h.a1:g} T + {h.a0:g}) J/(kg K); {h.source}"))
    return EXIT_OK


def markdown_reference() -> str:
    """The command-line reference (docs/cli.md) from the parser itself: every command,
    its one-line purpose, usage and options with their defaults.  Regenerate the page
    with ``python -c "from femhotspot.cli import markdown_reference as m; print(m(),
    end='')" > docs/cli.md`` (tests/test_docs.py checks that it is current)."""
    import os

    width = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"          # usage lines wrap the same on every terminal
    try:
        p = build_parser()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        usages = {name: sp.format_usage() for name, sp in sub.choices.items()}
    finally:
        if width is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = width
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = ["# Command line", "",
           "`femhotspot COMMAND [options]`; `femhotspot COMMAND --help` prints the same. "
           "Exit status: 0 success, 2 bad input, 3 numerical failure of the model, 4 sweep "
           "cases lost to the infrastructure (rerun to retry), 130 interrupted, 143 "
           "terminated (SIGTERM).", ""]
    for name, sp in sub.choices.items():
        out += [f"## `femhotspot {name}`", "", helps.get(name, "") + ".", "", "```text",
                usages[name].replace("usage: ", "").strip(), "```", "",
                "| option | default | what |", "|---|---|---|"]
        for a in sp._actions:
            if not a.option_strings or "--help" in a.option_strings:
                continue
            opt = ", ".join(f"`{o}`" for o in a.option_strings)
            if a.metavar:
                opt += f" `{a.metavar}`"
            default = "" if a.default in (None, False, argparse.SUPPRESS) or \
                isinstance(a.default, list) and not a.default else f"`{a.default}`"
            what = (a.help or "").replace("|", "/")
            if a.choices:
                what += f" (one of {', '.join(map(str, a.choices))})"
            out.append(f"| {opt} | {default} | {what} |")
        out.append("")
    return "\n".join(out)


def _given_settings(config: str | None, sets: list[str]) -> set[str]:
    """The sections and section.key names that --config or --set set explicitly."""
    given: set[str] = set()
    keys = [s.split("=", 1)[0].strip() for s in sets]
    if config:
        from .config import tomllib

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


def _cmd_ignition_threshold(args: argparse.Namespace) -> int:
    """Slowest igniting piston for each (phi0, R0): threshold.csv/json and a figure."""
    import csv
    import io

    from ._version import __version__
    from .config import apply_overrides, load_config
    from .files import OutputFolder, atomic_write_text, json_default
    from .studies.threshold import ignition_threshold

    phis = _float_list(args.phi0, "--phi0")
    if args.R0 and args.d50:
        raise InputError("ignition-threshold: give --R0 (radii) or --d50 (diameters), not "
                         "both")
    R0s = (_float_list(args.R0, "--R0") if args.R0 else
           [0.5 * d for d in _float_list(args.d50, "--d50")] if args.d50 else [None])
    sets = list(args.overrides)
    if args.kinetics:
        sets.insert(0, f"kinetics.preset={args.kinetics}")
    if args.dwell is not None:
        sets.append(f"hotspot.dwell={args.dwell!r}")
    base = load_config(args.config, sets)
    # the command's defaults (Henson, FE grains) stand in only for what the user did
    # not set; an explicit inert kinetics or hotspot.model = "none" is refused below
    given = _given_settings(args.config, sets)
    if base.kinetics.inert and "kinetics" not in given:
        base = apply_overrides(base, ["kinetics.preset=henson"])
    if base.hotspot.model == "none" and "hotspot.model" not in given:
        base = apply_overrides(base, ["hotspot.model=fem"])
    out = OutputFolder(args.out, force=args.force)
    out.check()
    # every (phi0, R0) is checked before the first bisection starts (a bad second
    # radius used to be refused after the first one's work)
    cases = [(p, apply_overrides(base, [f"wave.phi0={p!r}"] +
                                 ([f"grain.R0={r0!r}"] if r0 is not None else [])))
             for p in phis for r0 in R0s]
    executor, client = _executor_from_args(args)
    rows = []
    try:
        for p, cfg in cases:
            res = ignition_threshold(cfg, up_lo=args.up_min, up_hi=args.up_max,
                                     rtol=args.rtol, grid_check=not args.no_grid_check,
                                     max_nr=args.max_nr,
                                     executor=executor, progress=not args.quiet)
            rows.append(res)
            if not args.quiet:
                what = (f"{res.up_threshold:.2f} m/s (bracket {res.up_lo:.2f}-"
                        f"{res.up_hi:.2f}, {res.regime})" if res.up_threshold is not None
                        else ("below the yield state's particle speed (the weakest plastic "
                              "wave already ignites)" if res.below_steady_range else
                              f"below the search's lower end {res.up_hi:g} m/s (it ignites)"
                              if res.up_hi is not None else f"none up to {res.up_lo:g} m/s"))
                hs = cfg.hotspot
                grid = (f"{hs.model.upper()} {hs.element if hs.model == 'fem' else ''} "
                        f"nr = {res.nr}").replace("  ", " ")
                conv = ("" if not res.grids else
                        "; grids " + ", ".join(f"nr {g['nr']}: {g['up_hi']:.2f}"
                                               for g in res.grids)
                        + (f" ({'converged' if res.converged else 'NOT converged'} to "
                           "1 %)" if res.converged is not None else ""))
                print(f"phi0 = {p:g}, R0 = {_r0_label(cfg.grain.R0)}: threshold {what}; grain "
                      f"{grid}, {cfg.material.kinetics.name} kinetics, ignition "
                      f"criterion {hs.ignition}, Cv {hs.heat_capacity}, mut "
                      f"{res.mut:.3g} s{conv}", flush=True)
                for note in res.notes:
                    print(f"  note: {note}", flush=True)
    finally:
        if client is not None:
            client.close()
    buf = io.StringIO()
    cols = list(rows[0].as_row())
    units = {"phi0": "-", "R0": "m", "up_threshold": "m/s", "up_lo": "m/s",
             "up_hi": "m/s", "width": "m/s", "seconds": "s", "mut": "s", "nr": "-",
             "grid_change": "-"}
    w = csv.writer(buf)
    w.writerow([f"{c} [{units[c]}]" if c in units else c for c in cols])
    for r in rows:
        w.writerow(["" if v is None else v for v in r.as_row().values()])
    with out as tmp:
        atomic_write_text(tmp / "threshold.csv", buf.getvalue())
        atomic_write_text(tmp / "threshold.json", json.dumps(
            {"rows": [r.as_row() for r in rows],
             "probes": [{"phi0": r.phi0, "R0": r.R0, "probes": r.probes,
                         "grids": r.grids} for r in rows],
             "config": base.to_dict(), "femhotspot": __version__},
            indent=2, default=json_default) + "\n")
        from .plot import threshold_figure

        threshold_figure(rows, tmp / "threshold.png")
    if args.json:
        _print_json([r.as_row() for r in rows])
    return EXIT_OK


def _float_list(text: str, name: str) -> list[float]:
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} = {text!r}: give numbers separated by commas") from None
    if not vals:
        raise InputError(f"{name}: give at least one value")
    return vals


def _quiet_dask(args: argparse.Namespace) -> None:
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


def _executor_from_args(args: argparse.Namespace):
    """(executor, client): a Dask client's executor, or the local worker count."""
    if getattr(args, "scheduler", None):
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask: pip install 'femhotspot[dask]'") from None
        try:
            _quiet_dask(args)
            client = Client(args.scheduler, timeout="20s")
        except Exception as exc:  # noqa: BLE001 - dask raises many kinds
            raise InputError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
        return client.get_executor(), client
    if args.workers < 1:
        raise InputError(f"--workers {args.workers}: give 1 or more")
    return (None if args.workers == 1 else args.workers), None


class _Terminated(BaseException):
    """SIGTERM, turned into an exception so that temporary folders are removed."""


# SIGTERMs received by this process: a library that catches the _Terminated raised inside
# its code and raises its own error without chaining it still ends as "terminated".
_SIGNALLED: list[int] = []


def _install_sigterm():
    """Make SIGTERM unwind like Ctrl-C (cleanup runs), in the main thread only.

    Returns the previous handler (restored when :func:`main` returns), or None.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        _SIGNALLED.append(signum)
        raise _Terminated

    return signal.signal(signal.SIGTERM, handler)


def _interruption(exc: BaseException) -> type[BaseException] | None:
    """The Ctrl-C or SIGTERM behind an error raised while unwinding from it, if any.

    An interruption that lands inside a library's own cleanup surfaces as that library's
    error, with the interruption as its ``__context__``: SIGTERM while numpy's ``savez``
    closes a member makes ``ZipFile.close`` raise ValueError ("Can't close the ZIP file
    while there is an open writing handle").  Reported as a numerical failure (exit 3),
    that would blame the model for a signal; it is reported as the interruption, and so
    is any error after a SIGTERM was received (a library may re-raise without chaining).
    """
    if _SIGNALLED:
        return _Terminated
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, (KeyboardInterrupt, _Terminated)):
            return type(e)
        e = e.__cause__ or e.__context__
    return None


def _report_interruption(kind: type[BaseException], command: str | None = None) -> int:
    what = "terminated (SIGTERM)" if issubclass(kind, _Terminated) else "interrupted"
    if command == "sweep":
        # a sweep writes each case whole as it finishes: those are kept
        state = ("the cases that had finished are in the sweep folder, each whole; rerun "
                 "the same command to resume")
    else:
        state = "nothing was written (an existing output folder is as it was)"
    print(f"femhotspot: {what}; {state}", file=sys.stderr)
    return 143 if issubclass(kind, _Terminated) else 130


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    _SIGNALLED.clear()
    previous = _install_sigterm()
    try:
        with warnings.catch_warnings():
            # a warning is one line, as an error is; under --quiet the two whose content
            # summary.json records (energy_error_max, refinement_met) are not printed
            warnings.showwarning = _show_warning
            if "--quiet" in argv and not debug:
                for cat in (EnergyLedgerWarning, RefinementWarning):
                    warnings.filterwarnings("ignore", category=cat)
            rc = _main(argv, debug)
        if _SIGNALLED and rc == 0:
            # the handler's exception was swallowed where Python ignores exceptions (a
            # GC callback, a __del__) and the command ran to its end: say so
            print("femhotspot: terminated (SIGTERM), but the signal was swallowed by the "
                  "interpreter and the command had finished: its output was written "
                  "whole", file=sys.stderr)
            return 143
        return rc
    finally:
        if previous is not None:
            import signal

            signal.signal(signal.SIGTERM, previous)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Print a warning as one line, ``femhotspot: warning: ...`` (no source line)."""
    print(f"femhotspot: warning: {message}", file=sys.stderr if file is None else file)


def _main(argv: list[str], debug: bool) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "func", None) is None:
            build_parser().print_help(sys.stderr)
            print("femhotspot: error: no command given; choose one of the commands above "
                  "(femhotspot run is the main job)", file=sys.stderr)
            return EXIT_INPUT
        if not getattr(args, "quiet", False):
            from ._jit import missing_numba_note

            note = missing_numba_note()
            if note:
                print(f"femhotspot: note: {note}", file=sys.stderr)
        rc = args.func(args)
        sys.stdout.flush()          # a closed pipe shows here, inside the handler
        return rc
    except BrokenPipeError:
        # a reader that stops early (`femhotspot endstate --json | head`) is not an
        # error: no message; stdout goes to devnull so that the interpreter's own flush
        # at exit does not fail again; 141 = 128 + SIGPIPE, what a shell tool gives
        _silence_stdout()
        return EXIT_PIPE
    except (KeyboardInterrupt, _Terminated) as exc:
        return _report_interruption(type(exc), getattr(args, "command", None))
    except Exception as exc:
        kind = _interruption(exc)
        if kind is not None:
            return _report_interruption(kind, getattr(args, "command", None))
        return _report_error(exc, debug)


#: Exit status when stdout was closed by its reader (128 + SIGPIPE).
EXIT_PIPE = 141


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a descriptor (a test)
        pass


def _report_error(exc: Exception, debug: bool) -> int:
    """Print one line for a failure and return its exit status.

    Bad input always arrives as InputError (argparse's errors included) or OSError (a
    file); any other ValueError or RuntimeError comes from a numerical method (a SciPy
    root finder without a bracket, a LAPACK failure): a numerical failure, exit 3.
    Anything else is a bug and propagates with its traceback, as does every error under
    ``--debug``.
    """
    numerical = (NumericalError, ArithmeticError, RuntimeError, ValueError,
                 np.linalg.LinAlgError)
    if debug or not isinstance(exc, (InputError, OSError, *numerical)):
        raise exc
    if isinstance(exc, (InputError, OSError)):
        print(f"femhotspot: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    text = str(exc) or type(exc).__name__
    if not isinstance(exc, NumericalError):
        text = f"{type(exc).__name__}: {text}"
    print(f"femhotspot: numerical failure: {text}", file=sys.stderr)
    return EXIT_NUMERICAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
