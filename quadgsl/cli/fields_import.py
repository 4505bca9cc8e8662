"""``quadgsl import gaden``: a GADEN scenario folder as a quadgsl scenario TOML and its field."""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from collections.abc import Iterator

from quadgsl.cli import args as A
from quadgsl.io import print_json


@contextlib.contextmanager
def warnings_to_stderr() -> Iterator[None]:
    """Print the warnings given inside the block as ``warning: MESSAGE`` lines on stderr (stdout
    keeps only the result or the ``--json`` line)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)


def help_of(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """``parser`` set to print its help (exit status 2) when run without a subcommand."""

    def show(args: argparse.Namespace) -> int:
        parser.print_help()
        return 2

    parser.set_defaults(func=show)
    return parser


def add_import(subparsers: argparse._SubParsersAction) -> None:
    imp = help_of(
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
            "height); the arena is the free region around GADEN's empty point; every outlet STL "
            "(door, window) is scanned over its own height; the inlet and the outlet are --inlet "
            "and --outlet, else the openings the CFD wind enters and leaves by, else the "
            "opening nearest the source (inlet) and the one farthest from it (outlet). The TOML "
            "names the wind CSV series, so `quadgsl fields build` of it rebuilds the same flow; "
            "without wind CSV files the wind is solved at --wind-speed."
        ),
    )
    g.add_argument("scenario_dir", metavar="SCENARIO_DIR", help="the GADEN scenario folder")
    g.add_argument("--simulation", required=True, metavar="NAME", help="simulations/NAME.yaml")
    g.add_argument("--out", required=True, metavar="DIR", help="folder for NAME.toml and NAME.npz")
    g.add_argument(
        "--resolution",
        type=A.positive_float,
        default=None,
        metavar="M",
        help="raster cell (m) of the footprints and of the wind (default: GADEN's cell_size, "
        "else 0.1); a rebuild of the TOML needs the same --wind-cell",
    )
    g.add_argument(
        "--slice-height",
        type=A.finite_float,
        default=None,
        metavar="Z",
        help="height (m, GADEN frame) of the horizontal cut through the meshes, inside the walls' "
        "vertical extent (default: the source's z)",
    )
    for role, what in (("inlet", "the whole wall"), ("outlet", "its widest opening")):
        g.add_argument(
            f"--{role}",
            default=None,
            metavar="NAME|SIDE",
            help=f"the {role}: an opening (its STL file stem) or a wall west|east|south|north "
            f"({what}); default: from the CFD wind, else by width",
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


def cmd_import_gaden(args: argparse.Namespace) -> int:
    # trimesh, yaml and the flow solver: imported when the command runs
    from quadgsl.plume.gaden import GadenImportParams, import_gaden

    A.check_output(args.out, "--out", "dir")
    params = GadenImportParams(
        resolution=args.resolution,
        slice_height=args.slice_height,
        inlet=args.inlet,
        outlet=args.outlet,
        wind_speed=args.wind_speed,
        fluctuation=args.fluctuation,
        wind_dt=args.wind_dt,
        build_fields=not args.no_fields,
    )
    # progress bars go to stderr, so they never mix with the --json line on stdout
    with warnings_to_stderr():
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
        for go in summary["openings"]:
            flow = "" if go["inflow"] is None else f", inflow {go['inflow']:+.3f} m/s"
            print(
                f"  opening {go['name']}: {go['side']} {go['start']:g}..{go['end']:g} m, "
                f"z {go['z'][0]:g}..{go['z'][1]:g} m{flow}: {go['role']}"
            )
    return 0
