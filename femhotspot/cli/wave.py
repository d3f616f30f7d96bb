"""The steady-wave commands: ``endstate``, ``hugoniot``, ``run``, ``export``,
``compare`` and ``presets``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ._common import (
    EXIT_OK,
    add_run_options,
    companion_run,
    config_from_args,
    figure_formats,
    finish_run,
    nr_list,
    parse_speed,
    print_json,
    r0_label,
    rows_csv,
)


# ------------------------------------------------------------------ commands
def _cmd_endstate(args: argparse.Namespace) -> int:
    from .. import HMX, end_state, load_material

    material = load_material(args.material) if args.material else HMX
    es = end_state(D=args.D, up=args.up, phi0=args.phi0, material=material)
    if args.json:
        from ..steady.endstate import ENDSTATE_UNITS

        print_json(es.as_dict(), ENDSTATE_UNITS)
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


def _cmd_cj(args: argparse.Namespace) -> int:
    """The Chapman-Jouguet detonation of the bed's products (HMX_JWL)."""
    from .. import HMX, load_material
    from ..eos.products import HMX_JWL, chapman_jouguet
    from ..errors import InputError

    material = load_material(args.material) if args.material else HMX
    if not 0.0 < args.phi0 <= 1.0:
        raise InputError(f"--phi0 = {args.phi0:g} must be in (0, 1] (the bed's solid "
                         "volume fraction; 1 is the crystal)")
    rho0 = args.phi0 * material.solid.rhos0
    cj = chapman_jouguet(HMX_JWL, rho0)
    out = {"phi0": args.phi0, "rho0": rho0, "D_CJ": cj.D, "P_CJ": cj.P, "rho_CJ": cj.rho,
           "u_CJ": cj.u, "c_CJ": cj.c, "e_CJ": cj.e, "gamma_CJ": cj.gamma,
           "products_eos": HMX_JWL.name, "source": HMX_JWL.source}
    if args.json:
        print_json(out, {"phi0": "-", "rho0": "kg/m3", "D_CJ": "m/s", "P_CJ": "Pa",
                         "rho_CJ": "kg/m3", "u_CJ": "m/s", "c_CJ": "m/s", "e_CJ": "J/kg",
                         "gamma_CJ": "-"})
        return EXIT_OK
    print(f"Chapman-Jouguet detonation of a bed at phi0 = {args.phi0:g} (rho0 = "
          f"{rho0:.1f} kg/m3), products: JWL {HMX_JWL.name}")
    print(f"  D_CJ     = {cj.D:10.1f} m/s     (least Rayleigh speed {cj.D_min:.1f} m/s)")
    print(f"  P_CJ     = {cj.P * 1e-9:10.3f} GPa     gamma_CJ = {cj.gamma:.4f}")
    print(f"  rho_CJ   = {cj.rho:10.1f} kg/m3   u_CJ = {cj.u:.1f} m/s, c_CJ = {cj.c:.1f} m/s")
    print(f"  products EOS: {HMX_JWL.source}")
    if args.phi0 < 0.99:
        print("  (the JWL is fitted to the full-density explosive: used outside its fit)")
    return EXIT_OK


def _cmd_hugoniot(args: argparse.Namespace) -> int:
    from .. import HMX, hugoniot, load_material
    from ..io import OutputFolder, write_csv

    material = load_material(args.material) if args.material else HMX
    out = OutputFolder(args.out, force=args.force)
    out.check()
    h = hugoniot(args.phi0, material, D_max=args.D_max, n=args.n)
    from ..plot import hugoniot_figure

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


def _cmd_run(args: argparse.Namespace) -> int:
    from ..io import OutputFolder, export_result
    from ..steady.solve import solve

    cfg = config_from_args(args)
    out = OutputFolder(args.out, force=args.force)
    out.check()
    result = solve(cfg, progress=not args.quiet)
    if cfg.grain.sizes is not None:
        from ..io import export_bed

        # a bed of several grain sizes: a folder per class, no melting companion
        with out as tmp:
            names = export_bed(result, tmp, figure_formats(args), figures=not args.no_figures)
        finish_run(args, result, names)
        return EXIT_OK
    companion = (companion_run(result, args) if result.has_grain and not args.no_figures
                 else None)
    with out as tmp:
        names = export_result(result, tmp, figure_formats(args), companion,
                              figures=not args.no_figures)
    finish_run(args, result, names)
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from ..io import OutputFolder, export_bed, export_result
    from ..steady.bed import BedResult, load_steady

    out = OutputFolder(args.out, force=args.force)
    result = load_steady(args.result)
    out.check()
    if isinstance(result, BedResult):
        with out as tmp:
            names = export_bed(result, tmp, figure_formats(args), figures=not args.no_figures)
        finish_run(args, result, names)
        return EXIT_OK
    companion = (companion_run(result, args) if result.has_grain and result.config is not None
                 and not args.no_figures else None)
    with out as tmp:
        names = export_result(result, tmp, figure_formats(args), companion,
                              figures=not args.no_figures)
    finish_run(args, result, names)
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    from ..io import OutputFolder, atomic_write_text
    from ..studies import compare as cmpmod

    cfg = config_from_args(args)
    out = OutputFolder(args.out, force=args.force)
    out.check()
    rows = cmpmod.compare(cfg, args.nr, progress=not args.quiet,
                          time_refinement=args.time)
    text = cmpmod.table(rows)
    conv = cmpmod.convergence(rows)
    from ..plot import convergence_figure

    with out as tmp:
        atomic_write_text(tmp / "compare.csv", rows_csv(rows))
        atomic_write_text(tmp / "compare.txt", text + "\n")
        from ..config import save_config

        save_config(cfg, tmp / "config.toml")
        w = cfg.wave
        name = f"D = {w.D} m/s" if w.D is not None else f"up = {w.up} m/s"
        convergence_figure(conv, tmp / "convergence.png", f"grain models, {name}")
    if args.json:
        print_json({"rows": [r.__dict__ for r in rows],
                     "convergence": {k: c.__dict__ for k, c in conv.items()}})
    elif not args.quiet:
        print(text)
        print(f"wrote {Path(args.out)}/compare.csv, compare.txt, convergence.png, config.toml")
    return EXIT_OK


def _cmd_presets(args: argparse.Namespace) -> int:
    """The names a configuration or an option can take, and where their values come
    from (``kinetics.preset``, ``--kinetics``, ``material``, ``hotspot.heat_capacity``)."""
    from ..grain.enthalpy import HEAT_CAPACITIES
    from ..material.kinetics import KINETICS, LAWS, SOURCES
    from ..material.params import MATERIALS

    kin = {name: {**dataclasses.asdict(k), "sources": SOURCES.get(name, {})}
           for name, k in KINETICS.items()}
    hcs = {name: (None if h is None else {**dataclasses.asdict(h)})
           for name, h in HEAT_CAPACITIES.items()}
    mats = {name: {sec: dataclasses.asdict(getattr(m, sec))
                   for sec in ("solid", "compaction", "grain")}
            for name, m in MATERIALS.items()}
    if args.json:
        print_json({"materials": mats, "kinetics": kin, "heat_capacities": hcs,
                    "rate_laws": dict(LAWS)})
        return EXIT_OK
    print("materials (material = NAME, or a TOML file):")
    for name, m in MATERIALS.items():
        g = m.grain
        print(f"  {name}: {type(m.solid).__name__} (rhos0 {m.solid.rhos0:g} kg/m3), "
              f"sigma0 {m.compaction.sigma0:g} Pa, R0 {r0_label(g.R0)}, Tm {g.Tm:g} K; the "
              "thesis' Table 4.1 and appendices")
    print("kinetics (--kinetics NAME, kinetics.preset = NAME):")
    for name, k in KINETICS.items():
        src = SOURCES.get(name, {})
        print(f"  {name}: Z {k.Z:.4g} 1/s, E {k.E:g} J/mol, Q {k.Q:g} J/kg, order "
              f"{k.order:g}; {src.get('Z', '')}")
        if src.get("Q") and src.get("Q") != src.get("Z"):
            print(f"      Q: {src['Q']}")
        if k.law:
            print(f"      law: {k.law} ({LAWS[k.law]})")
    print("rate laws (kinetics.law = NAME; unset: arrhenius):")
    for name, text in LAWS.items():
        print(f"  {name}: {text}")
    print("grain heat capacity (hotspot.heat_capacity = NAME):")
    for name, h in HEAT_CAPACITIES.items():
        print(f"  {name}: " + ("solid.Cv, constant (the thesis)" if h is None else
                               f"Cv(T) = {h.scale:g} T^3 / ({h.a3:g} T^3 + {h.a2:g} T^2 + "
                               f"{h.a1:g} T + {h.a0:g}) J/(kg K); {h.source}"))
    return EXIT_OK


# -------------------------------------------------------------------- parser
def add_endstate_command(sub) -> None:
    """The ``femhotspot endstate`` command's options."""
    e = sub.add_parser("endstate", help="end state for a wave speed D or piston speed up")
    g = e.add_mutually_exclusive_group(required=True)
    g.add_argument("--D", type=parse_speed, metavar="SPEED", help="wave speed [m/s]")
    g.add_argument("--up", type=parse_speed, metavar="SPEED", help="piston speed [m/s]")
    e.add_argument("--phi0", type=float, default=0.81, help="initial solid volume fraction")
    e.add_argument("--material", metavar="FILE.toml", help="material TOML (default HMX)")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=_cmd_endstate)


def add_cj_command(sub) -> None:
    """The ``femhotspot cj`` command's options."""
    c = sub.add_parser("cj", help="the Chapman-Jouguet detonation of the bed's products "
                       "(HMX JWL): the state a run to detonation ends at")
    c.add_argument("--phi0", type=float, default=0.81, help="initial solid volume fraction")
    c.add_argument("--material", metavar="FILE.toml",
                   help="material TOML (default HMX; its rhos0 sets the bed's density)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=_cmd_cj)


def add_hugoniot_command(sub) -> None:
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


def add_run_command(sub) -> None:
    """The ``femhotspot run`` command's options."""
    r = sub.add_parser("run", help="solve a wave and its hot spots; write results, "
                                   "ParaView files and figures (the main job)")
    add_run_options(r, "femhotspot-run")
    r.add_argument("--pdf", action="store_true", help="figures as PDF too")
    r.add_argument("--no-figures", action="store_true", help="skip the figures")
    r.set_defaults(func=_cmd_run)


def add_export_command(sub) -> None:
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


def add_presets_command(sub) -> None:
    """The ``femhotspot presets`` command's options."""
    ps = sub.add_parser("presets", help="list the material, kinetics and heat-capacity "
                        "presets, with their values and sources")
    ps.add_argument("--json", action="store_true", help="print one JSON object")
    ps.set_defaults(func=_cmd_presets)


def add_compare_command(sub) -> None:
    """The ``femhotspot compare`` command's options."""
    c = sub.add_parser("compare", help="FE P1, FE P2 and FD on refined radial grids")
    add_run_options(c, "femhotspot-compare")
    c.add_argument("--nr", type=nr_list, default=[25, 50, 100, 200, 400],
                   metavar="N,N,...", help="radial cell counts (default 25,50,100,200,400)")
    c.add_argument("--time", choices=("with-space", "fixed"), default="with-space",
                   help="refine the march steps with the grid (default) or keep them fixed")
    c.set_defaults(func=_cmd_compare)
