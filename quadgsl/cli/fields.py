"""``quadgsl fields …`` (build / info / sample / show / generate / export) and ``quadgsl import``.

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
from quadgsl.cli.fields_export import add_export
from quadgsl.cli.fields_import import add_import, help_of, warnings_to_stderr
from quadgsl.io import print_json

#: FieldParams defaults repeated for --help without importing numpy at registration
#: (test_plume_cli checks they agree with quadgsl.plume.field.FieldParams).
FIELD_DEFAULTS = {"conc_cell": 0.25, "conc_dt": 1.0, "wind_cell": 0.1, "wind_store_cell": 0.5}

FIELD_HELP = "field .npz path or shipped scenario name"

#: The names of quadgsl.scenario.family_registry.FAMILIES, repeated for --help without importing
#: numpy at registration (tests/scenario/test_family_suites.py checks they agree).
FAMILY_NAMES = ("classic", "wide", "large", "gaden-like")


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
    c = b.add_argument_group(
        "bring-your-own CFD",
        "Build in a CFD wind instead of a solved one: ParaView cell-centre CSVs NAME_0.csv, "
        "NAME_1.csv, ... (OpenFOAM's or GADEN's exports). A scenario whose [wind] table names a "
        "csv series uses it without these options.",
    )
    c.add_argument(
        "--wind-csv",
        metavar="PATTERN",
        default=None,
        help="the series: a prefix dir/NAME, a folder holding one series, or one file",
    )
    c.add_argument(
        "--wind-dt",
        type=A.positive_float,
        default=None,
        metavar="S",
        help="seconds between the CSV files (required with --wind-csv)",
    )
    c.add_argument(
        "--slice-height",
        type=A.finite_float,
        default=None,
        metavar="Z",
        help="cut the 3-D CFD data at Z m above the floor (default: all points, 2-D)",
    )
    c.add_argument(
        "--csv-origin",
        type=A.finite_float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="the CSV-frame point of the arena's SW corner on the floor (default 0 0 0)",
    )
    c.add_argument(
        "--wind-openfoam",
        metavar="CASE_DIR",
        default=None,
        help="an OpenFOAM case folder: not read directly; export its cell centres "
        "with ParaView (Cell Centers, Save Data as CSV) and use --wind-csv",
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
        "--video",
        type=Path,
        default=None,
        metavar="FILE.mp4",
        help="also (or instead of --out) a video of the plume alone over the field's time",
    )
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


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``fields`` (build, info, sample, show, generate) and ``import`` (gaden)."""
    p = help_of(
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
    add_export(sub)
    add_import(subparsers)


def _given_wind(
    args: argparse.Namespace, sc: Any, uniform: Any, build_wind: Any, spec_cls: Any
) -> tuple[Any, str | None, Any]:
    """``(wind, wind_model, cfd_check)`` of ``fields build``: uniform, a CSV series (the options'
    or the scenario's own), else ``(None, None, None)`` for the flow solver."""
    if args.wind_openfoam is not None:
        raise QuadgslError(
            f"--wind-openfoam {args.wind_openfoam}: OpenFOAM cases are not read directly; export "
            "the cell centres with ParaView (Cell Centers filter, Save Data as CSV, one file per "
            "time) and pass them with --wind-csv PATTERN --wind-dt S"
        )
    if args.wind_csv is None:
        for flag, v in (("--wind-dt", args.wind_dt), ("--slice-height", args.slice_height),
                        ("--csv-origin", args.csv_origin)):  # fmt: skip
            if v is not None:
                raise QuadgslError(f"{flag} needs --wind-csv PATTERN")
    elif args.wind_dt is None:
        raise QuadgslError("--wind-csv needs --wind-dt S (seconds between the files)")
    if args.uniform_wind:
        if args.wind_csv is not None:
            raise QuadgslError("--uniform-wind and --wind-csv exclude each other")
        return uniform(sc), "uniform (inlet speed, inlet to outlet)", None
    spec = None
    if args.wind_csv is not None:
        origin = tuple(args.csv_origin) if args.csv_origin is not None else (0.0, 0.0, 0.0)
        spec = spec_cls(args.wind_csv, args.wind_dt, args.slice_height, origin)
    return build_wind(sc, args.wind_cell, spec)


def cmd_build(args: argparse.Namespace) -> int:
    # numpy, the flow solver and the filament model: imported when the command runs
    from quadgsl.plume.cfd_wind import CsvSpec, build_wind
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
    with warnings_to_stderr():
        wind, model, check = _given_wind(args, sc, inlet_outlet_uniform_wind, build_wind, CsvSpec)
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
    if check is not None:
        summary["wind_check"] = check.as_dict()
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


def wind_source_label(model: str | None) -> str:
    """What the field's wind is, from its ``wind_model``: "solved" by quadgsl's flow solver or
    "given" (a CFD series, a uniform wind, a caller's series), with the model text."""
    text = str(model or "")
    if text.startswith("uniform"):
        return f"given: {text}"
    if text.startswith("given"):
        rest = text.split(":", 1)[1].strip() if ":" in text else "by the caller of build_field"
        return f"given: {rest}"
    return f"solved: {text}" if text else "given: unnamed"


def cmd_info(args: argparse.Namespace) -> int:
    # numpy and the field loader: imported when the command runs
    from quadgsl.plume.field import load_field

    f = load_field(args.field)
    info = f.info()
    info["wind_source"] = wind_source_label(f.meta.get("wind_model"))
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

    if args.out is None and args.video is None:
        raise QuadgslError("--out FILE.png (or --video FILE.mp4) is required")
    if args.out is not None:
        A.check_output(args.out, "--out", "file", suffix=".png")
    if args.video is not None:
        A.check_output(args.video, "--video", "file", suffix=".mp4")
    f = load_field(args.field)
    t = f.duration_s if args.time is None else args.time
    res: dict[str, str] = {}
    if args.out is not None:
        try:
            plot_field(f, t, args.out, z=args.z, mean=args.mean)
        except OSError as exc:
            raise QuadgslError(f"--out {args.out}: cannot write: {exc.strerror or exc}") from None
        res["out"] = str(args.out)
    if args.video is not None:
        write_field_video(f, args.video)
        res["video"] = str(args.video)
    for path in res.values():
        print(f"wrote {path}")
    if args.json:
        print_json(res)
    return 0


def write_field_video(field: Any, path: Path) -> None:
    """``fields show --video``: the plume alone over the field's time, by
    :func:`quadgsl.sim.plume_video.write_plume_video` (a clear error in a build without it)."""
    try:
        # the video writer (MuJoCo-free but with ffmpeg/matplotlib): imported only for --video
        from quadgsl.sim.plume_video import write_plume_video
    except ImportError:
        raise QuadgslError(
            "--video: the plume video writer (quadgsl.sim.plume_video) is not in this build"
        ) from None
    try:
        write_plume_video(field, path)
    except OSError as exc:
        raise QuadgslError(f"--video {path}: cannot write: {exc.strerror or exc}") from None
