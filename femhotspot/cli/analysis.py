"""The commands of many runs: ``sweep``, ``calibrate``, ``sensitivity``,
``fit-quasistatic`` and ``ignition-threshold``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from ..errors import (
    InputError,
    NumericalError,
    SweepLostError,
)
from ._common import (
    EXIT_LOST,
    EXIT_OK,
    executor_from_args,
    float_list,
    given_settings,
    print_json,
    quiet_dask,
    r0_label,
)

SWEEP_AXES = ("up", "D", "phi0", "omega", "muc", "R0", "d50")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..config import load_config
    from ..studies.sweep import make_cases, parse_axis, sweep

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
            quiet_dask(args)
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
        from ..steady.result import WaveResult

        for c in cases:
            p = root / c.folder_name / "result.npz"
            if p.exists():
                results[c.folder_name] = WaveResult.load(p)
    from ..plot import sweep_figures

    figs = sweep_figures(res.rows(), res.axis_columns(), root, results,
                         units=res.axis_units())
    rows = res.rows()
    if args.json:
        print_json({"rows": rows})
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
    from ..config import load_config
    from ..files import OutputFolder
    from ..studies.calibrate import calibrate, read_observations

    fit = _fit_spec(args.fit)
    read_observations(args.data)             # a bad file fails before the folder is made
    base = load_config(args.config, list(args.overrides))
    out = OutputFolder(args.out, force=args.force)
    out.check()
    executor, client = executor_from_args(args)
    try:
        res = calibrate(args.data, fit, base=base, executor=executor,
                        progress=not args.quiet and not args.json,
                        posterior=args.posterior or 0, walkers=args.walkers_mcmc,
                        burn=args.burn, seed=args.seed, jac_step=args.jac_step)
    finally:
        if client is not None:
            client.close()
    with out as tmp:
        names = res.save(tmp)
    if args.json:
        print_json(res.summary())
    elif not args.quiet:
        print(repr(res))
        print(f"  wrote {Path(args.out)}/: {', '.join(names)} (femhotspot run --config "
              f"{args.out}/calibrated.toml runs the calibrated model)")
    return EXIT_OK


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from ..config import load_config
    from ..files import OutputFolder
    from ..studies.sensitivity import parse_distribution, sensitivity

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
    executor, client = executor_from_args(args)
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
        print_json(res.summary())
    elif not args.quiet:
        print(repr(res))
        print(f"  wrote {Path(args.out)}/: {', '.join(names)}")
    return EXIT_OK


def _cmd_fit_quasistatic(args: argparse.Namespace) -> int:

    import tomli_w

    from ..io import OutputFolder, atomic_write_text, write_csv
    from ..studies import quasistatic as qs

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
    from ..material.params import HMX

    fp = HMX.compaction.fp if fp is None else fp
    cf = HMX.compaction.cf if cf is None else cf
    fit = qs.fit_intergranular_stress(phi, beta, fp=fp, cf=cf)
    from ..plot import quasistatic_figure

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
        print_json(dataclasses.asdict(fit))
    elif not args.quiet:
        print(f"sigma0 = {fit.sigma0 * 1e-6:.4f} +- {fit.stderr_sigma0 * 1e-6:.4f} MPa, "
              f"kappa = {fit.kappa:.5f} +- {fit.stderr_kappa:.5f}  (fp = {fit.fp:.4f}, "
              f"cf = {fit.cf:.4f}, {fit.n} points, rms log residual {fit.rms_log:.3f})")
        print(f"wrote {Path(args.out)}/fit.json, compaction.toml, reduced.csv, fit.png")
    return EXIT_OK


def _cmd_ignition_threshold(args: argparse.Namespace) -> int:
    """Slowest igniting piston for each (phi0, R0): threshold.csv/json and a figure."""
    import csv
    import io

    from .._version import __version__
    from ..config import apply_overrides, load_config
    from ..files import OutputFolder, atomic_write_text, json_default
    from ..studies.threshold import ignition_threshold

    phis = float_list(args.phi0, "--phi0")
    if args.R0 and args.d50:
        raise InputError("ignition-threshold: give --R0 (radii) or --d50 (diameters), not "
                         "both")
    R0s = (float_list(args.R0, "--R0") if args.R0 else
           [0.5 * d for d in float_list(args.d50, "--d50")] if args.d50 else [None])
    sets = list(args.overrides)
    if args.kinetics:
        sets.insert(0, f"kinetics.preset={args.kinetics}")
    if args.dwell is not None:
        sets.append(f"hotspot.dwell={args.dwell!r}")
    base = load_config(args.config, sets)
    # the command's defaults (Henson, FE grains) stand in only for what the user did
    # not set; an explicit inert kinetics or hotspot.model = "none" is refused below
    given = given_settings(args.config, sets)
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
    executor, client = executor_from_args(args)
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
                print(f"phi0 = {p:g}, R0 = {r0_label(cfg.grain.R0)}: threshold {what}; grain "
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
        from ..plot import threshold_figure

        threshold_figure(rows, tmp / "threshold.png")
    if args.json:
        print_json([r.as_row() for r in rows])
    return EXIT_OK


def add_sweep_command(sub) -> None:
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


def add_fit_quasistatic_command(sub) -> None:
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


def add_calibrate_command(sub) -> None:
    """The ``femhotspot calibrate`` command's options."""
    cb = sub.add_parser("calibrate",
                        help="fit model parameters to measured wave speeds, end states, "
                             "zone lengths, quasi-static stresses or run distances to "
                             "detonation, with error bars")
    cb.add_argument("data", metavar="DATA.csv",
                    help="rows: controls (up [m/s], phi0, any section.key) and observed "
                         "D [m/s], phi_end, Ps_end [Pa], zone_length [m] (or phi with beta "
                         "[Pa], quasi-static; or run_distance [m], time_to_detonation [s] "
                         "of the base's piston run, --config PISTON.toml), each with an "
                         "optional sigma_<name>")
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
    cb.add_argument("--jac-step", type=float, metavar="H",
                    help="relative step of the Jacobian's central differences in the "
                         "fitted variables (default 1e-4; 0.1 with a piston row, whose run "
                         "distance wiggles with the fronts' cell crossings)")
    cb.add_argument("--force", action="store_true", help="replace an existing output folder")
    cb.add_argument("--json", action="store_true", help="print the result as JSON")
    cb.add_argument("--quiet", action="store_true", help="print nothing on success")
    cb.set_defaults(func=_cmd_calibrate)


def add_sensitivity_command(sub) -> None:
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


def add_ignition_threshold_command(sub) -> None:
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
