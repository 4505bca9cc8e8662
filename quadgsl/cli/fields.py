"""``quadgsl fields …`` (build / info / sample / show / generate) and ``quadgsl import gaden``.

A FIELD argument is a ``.npz`` path or a shipped scenario name (``empty15`` is
``fields/empty15.npz``).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError
from quadgsl.cli import args as A
from quadgsl.io import print_json

#: FieldParams defaults repeated for --help without importing numpy at registration
#: (test_plume_cli checks they agree with quadgsl.plume.field.FieldParams).
FIELD_DEFAULTS = {"conc_cell": 0.25, "conc_dt": 1.0, "wind_cell": 0.1, "wind_store_cell": 0.5}

FIELD_HELP = "field .npz path or shipped scenario name"

#: The names of quadgsl.scenario.family_registry.FAMILIES, repeated for --help without importing
#: numpy at registration (tests/scenario/test_family_suites.py checks they agree).
FAMILY_NAMES = ("classic", "wide", "large", "gaden-like")


def _help_of(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    def show(args: argparse.Namespace) -> int:
        parser.print_help()
        return 2

    parser.set_defaults(func=show)
    return parser


def _add_build(sub: argparse._SubParsersAction) -> None:
    b = sub.add_parser(
        "build",
        help="simulate a scenario's wind and filaments into a field file",
        description="Solve the wind, run the filament model and write the field (atomically).",
    )
    b.add_argument("scenario", metavar="SCENARIO", help="scenario TOML path or shipped name")
    b.add_argument("--out", required=True, type=Path, metavar="FILE.npz", help="output field")
    b.add_argument(
        "--seed", type=A.seed, default=None, help="random seed (default: the scenario's seed)"
    )
    b.add_argument(
        "--uniform-wind",
        action="store_true",
        help="skip the flow solver: uniform inlet-speed wind from inlet to outlet (quick looks)",
    )
    b.add_argument(
        "--source-fraction",
        type=float,
        default=0.0,
        metavar="X",
        help="mole fraction (0..1) of the gas in a fresh filament for its buoyancy: 0 (default) "
        "= the filament's own ppm, 1 = a pure-gas release such as dry ice, which slumps",
    )
    d = FIELD_DEFAULTS
    for name, what in (
        ("conc_cell", "concentration grid cell (m"),
        ("conc_dt", "concentration frame interval (s"),
        ("wind_cell", "flow-solver cell (m"),
        ("wind_store_cell", "stored wind grid cell (m"),
    ):
        b.add_argument(
            f"--{name.replace('_', '-')}",
            type=A.positive_float,
            default=d[name],
            help=f"{what}, default {d[name]})",
        )
    b.set_defaults(func=cmd_build)


def _add_info_sample(sub: argparse._SubParsersAction) -> None:
    i = sub.add_parser("info", help="summary of a field (source, size, duration, mean wind, grids)")
    i.add_argument("field", metavar="FIELD", help=FIELD_HELP)
    i.set_defaults(func=cmd_info)

    s = sub.add_parser(
        "sample",
        help="concentration and wind at points and times",
        description="Sample a field. Output: time, at, concentration_ppm[time][point], "
        "wind[time][point].",
    )
    s.add_argument("field", metavar="FIELD", help=FIELD_HELP)
    s.add_argument(
        "--at",
        action="append",
        type=A.point3,
        required=True,
        metavar="X,Y,Z",
        help="a point (m); repeatable",
    )
    s.add_argument(
        "--time",
        action="append",
        type=A.finite_float,
        required=True,
        metavar="T",
        help="a time (s); repeatable",
    )
    s.set_defaults(func=cmd_sample)


def _add_show_generate(sub: argparse._SubParsersAction) -> None:
    w = sub.add_parser(
        "show", help="draw the concentration map, wind arrows, obstacles and source to a PNG"
    )
    w.add_argument("field", metavar="FIELD", help=FIELD_HELP)
    w.add_argument(
        "--time", type=A.finite_float, default=None, help="time (s); default: the field's end"
    )
    w.add_argument(
        "--z", type=A.finite_float, default=None, help="slice height (m); default: the source's"
    )
    w.add_argument(
        "--mean", action="store_true", help="draw the time average over the stationary part instead"
    )
    w.add_argument("--out", type=Path, default=None, metavar="FILE.png", help="output PNG")
    w.add_argument(
        "--png",
        type=Path,
        dest="out",
        action=A.DeprecatedAlias,
        new="--out",
        help=argparse.SUPPRESS,
    )
    w.set_defaults(func=cmd_show)

    g = sub.add_parser(
        "generate",
        help="write a seeded family of random obstacle scenarios (TOML)",
        description="Random scenarios of a family (quadgsl.scenario.family_registry): "
        "classic (the default: opposite whole-wall inlet/outlet, blocks clear of both, the source "
        "upwind), wide (corridors, rooms, pillars, U-shapes, clutter; partial openings; the "
        "source anywhere), large (20-30 m arenas) or gaden-like (rooms, maze, office). Every "
        "scenario has its source and named starts on connected free navigation cells.",
    )
    g.add_argument(
        "--family",
        default="classic",
        metavar="NAME",
        help=f"scenario family: {', '.join(FAMILY_NAMES)} (default classic)",
    )
    g.add_argument(
        "--seed", type=A.seed, required=True, help="family seed (same seed, same scenarios)"
    )
    g.add_argument("--n", type=A.positive_int, required=True, help="number of scenarios")
    g.add_argument(
        "--prefix",
        default=None,
        help="names are PREFIX_00, PREFIX_01, ... (default: the family's, gen for classic)",
    )
    g.add_argument(
        "--rough",
        action="store_true",
        help="give every scenario rough ground (bump 0.035 m, spacing 0.3 m)",
    )
    g.add_argument(
        "--out", type=Path, default=Path("scenarios"), metavar="DIR", help="folder for the TOMLs"
    )
    g.add_argument(
        "--out-dir",
        type=Path,
        dest="out",
        action=A.DeprecatedAlias,
        new="--out",
        help=argparse.SUPPRESS,
    )
    g.set_defaults(func=cmd_generate)


def _add_import(subparsers: argparse._SubParsersAction) -> None:
    imp = _help_of(
        subparsers.add_parser(
            "import",
            help="import scenarios made for other simulators (GADEN)",
            description="Import scenarios made for other gas-dispersion simulators.",
        )
    )
    sub = imp.add_subparsers(dest="import_kind", metavar="KIND")
    g = sub.add_parser(
        "gaden",
        help="a GADEN scenario folder -> scenario TOML + precomputed field",
        description=(
            "Convert a GADEN scenario folder (cad_models/*.stl, params/preproc_params.yaml, "
            "simulations/NAME.yaml, wind_simulations/..._i.csv) into OUT/NAME.toml and the field "
            "OUT/NAME.npz. The STL meshes are sliced at --slice-height (default: the source "
            "height); the arena is the free region around GADEN's empty point; the widest outlet "
            "becomes the outlet. Without wind CSV files the wind is solved, with the inlet on the "
            "whole wall --inlet (default: the wall opposite the outlet) at --wind-speed."
        ),
    )
    g.add_argument("scenario_dir", metavar="SCENARIO_DIR", help="the GADEN scenario folder")
    g.add_argument("--simulation", required=True, metavar="NAME", help="simulations/NAME.yaml")
    g.add_argument("--out", required=True, metavar="DIR", help="folder for NAME.toml and NAME.npz")
    g.add_argument(
        "--resolution",
        type=A.positive_float,
        default=0.1,
        metavar="M",
        help="raster cell (m) of the footprints and of a solved wind (default 0.1)",
    )
    g.add_argument(
        "--slice-height",
        type=A.finite_float,
        default=None,
        metavar="Z",
        help="height (m, GADEN frame) of the horizontal cut through the meshes (default: source z)",
    )
    g.add_argument(
        "--inlet",
        choices=("west", "east", "south", "north"),
        default=None,
        help="inlet wall when the wind is solved (default: opposite the outlet)",
    )
    g.add_argument(
        "--wind-speed",
        type=A.positive_float,
        default=0.5,
        metavar="M_S",
        help="inlet speed (m/s) when the wind is solved (default 0.5)",
    )
    g.add_argument(
        "--fluctuation",
        type=A.non_negative_float,
        default=0.1,
        help="relative inlet speed fluctuation when solved (default 0.1)",
    )
    g.add_argument(
        "--wind-dt",
        type=A.positive_float,
        default=None,
        metavar="S",
        help="seconds between wind CSV files (default: gaden_params.yaml wind_time_step, else 1)",
    )
    g.add_argument("--no-fields", action="store_true", help="write the scenario TOML only")
    g.add_argument("--seed", type=A.seed, default=0, help="seed of the wind and the filaments")
    g.set_defaults(func=cmd_import_gaden)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``fields`` (build, info, sample, show, generate) and ``import`` (gaden)."""
    p = _help_of(
        subparsers.add_parser(
            "fields",
            help="build, inspect, sample and draw precomputed plume fields",
            description="Precomputed plume fields (wind + gas). FIELD is a .npz path or a shipped "
            "scenario name.",
        )
    )
    sub = p.add_subparsers(dest="fields_command", metavar="SUBCOMMAND")
    _add_build(sub)
    _add_info_sample(sub)
    _add_show_generate(sub)
    _add_import(subparsers)


def cmd_build(args: argparse.Namespace) -> int:
    # numpy, the flow solver and the filament model: imported when the command runs
    from quadgsl.plume.field import FieldParams, build_field
    from quadgsl.plume.filaments import inlet_outlet_uniform_wind
    from quadgsl.scenario import load_scenario

    params = dataclasses.replace(
        FieldParams(),
        conc_cell=args.conc_cell,
        conc_dt=args.conc_dt,
        wind_cell=args.wind_cell,
        wind_store_cell=args.wind_store_cell,
        sim=dataclasses.replace(FieldParams().sim, source_fraction=args.source_fraction),
    )
    A.check_output(args.out, "--out", "file")
    sc = load_scenario(args.scenario)
    wind: Any = None
    model = None
    if args.uniform_wind:
        wind = inlet_outlet_uniform_wind(sc)
        model = "uniform (inlet speed, inlet to outlet)"
    t0 = time.perf_counter()
    try:
        f = build_field(
            sc,
            args.out,
            seed=args.seed,
            wind=wind,
            params=params,
            wind_model=model,
            progress=not args.no_progress,
        )
    except OSError as exc:
        raise QuadgslError(f"--out {args.out}: cannot write: {exc.strerror or exc}") from None
    dt = time.perf_counter() - t0
    summary = {
        "out": str(args.out),
        "scenario": sc.name,
        "seed": f.seed,
        "seconds": round(dt, 2),
        "bytes": args.out.stat().st_size,
        "wind_model": f.meta["wind_model"],
    }
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.out} ({summary['bytes'] / 1e6:.2f} MB) in {dt:.1f} s")
    return 0


def cmd_generate(args: argparse.Namespace) -> int:
    # the scenario module pulls in numpy: imported when the command runs
    from quadgsl.scenario import HELD_OUT_TERRAIN, save_scenario
    from quadgsl.scenario.family_registry import get_family

    family = get_family(args.family)
    A.check_output(args.out, "--out", "dir")
    terrain = HELD_OUT_TERRAIN if args.rough else None
    paths = []
    for sc in family.generate(args.seed, args.n, args.prefix, terrain):
        path = save_scenario(sc, args.out / f"{sc.name}.toml")
        paths.append(str(path))
        print(path)
    if args.json:
        print_json({"out": str(args.out), "scenarios": paths})
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    # numpy and the field loader: imported when the command runs
    from quadgsl.plume.field import load_field

    info = load_field(args.field).info()
    if args.json:
        print_json(info)
    else:
        for k, v in info.items():
            print(f"{k}: {v}")
    return 0


def cmd_sample(args: argparse.Namespace) -> int:
    # numpy and the field loader: imported when the command runs
    import numpy as np

    from quadgsl.plume.field import load_field

    f = load_field(args.field)
    pts = np.array(args.at, dtype=float)
    conc, wind = [], []
    for t in args.time:
        conc.append(f.concentration(pts, t).tolist())
        wind.append(f.wind(pts, t).tolist())
    out = {"time": list(args.time), "at": pts.tolist(), "concentration_ppm": conc, "wind": wind}
    if args.json:
        print_json(out)
    else:
        for t, cs, ws in zip(args.time, conc, wind):
            for p, c, w in zip(pts.tolist(), cs, ws):
                print(f"t={t:g} at={p}: {c:.4g} ppm, wind=({w[0]:.3f}, {w[1]:.3f}, {w[2]:.3f}) m/s")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    # numpy, the field loader and matplotlib: imported when the command runs
    from quadgsl.plume.field import load_field
    from quadgsl.plume.plots import plot_field

    if args.out is None:
        raise QuadgslError("--out FILE.png is required")
    A.check_output(args.out, "--out", "file", suffix=".png")
    f = load_field(args.field)
    t = f.duration_s if args.time is None else args.time
    try:
        plot_field(f, t, args.out, z=args.z, mean=args.mean)
    except OSError as exc:
        raise QuadgslError(f"--out {args.out}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {args.out}")
    if args.json:
        print_json({"out": str(args.out)})
    return 0


def cmd_import_gaden(args: argparse.Namespace) -> int:
    # trimesh, yaml and the flow solver: imported when the command runs
    from quadgsl.plume.gaden import GadenImportParams, import_gaden

    A.check_output(args.out, "--out", "dir")
    params = GadenImportParams(
        resolution=args.resolution,
        slice_height=args.slice_height,
        inlet=args.inlet,
        wind_speed=args.wind_speed,
        fluctuation=args.fluctuation,
        wind_dt=args.wind_dt,
        build_fields=not args.no_fields,
    )
    # progress bars go to stderr, so they never mix with the --json line on stdout
    summary = import_gaden(
        args.scenario_dir,
        args.simulation,
        args.out,
        params,
        seed=args.seed,
        progress=not args.no_progress,
    )
    if args.json:
        print_json(summary)
    else:
        print(f"scenario: {summary['scenario']}")
        print(f"fields:   {summary['fields']}")
        print(
            f"arena {summary['size'][0]:g} x {summary['size'][1]:g} m, {summary['obstacles']} "
            f"boxes, outlet {summary['outlet']['side']}, inlet {summary['inlet']['side']}, "
            f"wind {summary['wind']}"
        )
    return 0
