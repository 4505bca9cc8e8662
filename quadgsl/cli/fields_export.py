"""``quadgsl fields export``: a field as a CF-style netCDF or Zarr dataset for xarray users."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadgsl.cli import args as A
from quadgsl.io import print_json

#: quadgsl.plume.export.FORMATS, repeated for --help without importing numpy at registration.
EXPORT_FORMATS = ("netcdf", "zarr")


def add_export(sub: argparse._SubParsersAction) -> None:
    """Add ``fields export FIELD --format netcdf|zarr --out FILE``."""
    e = sub.add_parser(
        "export",
        help="write a field as CF-style netCDF or Zarr (readable by xarray)",
        description="Write the field's gas and wind frames with their coordinate vectors (x, y, "
        "z, time: cell centres in m, s; CF units and standard names) as netCDF (scipy's netCDF-3 "
        "writer unless netCDF4 is installed) or Zarr. Needs xarray: pip install 'quadgsl[export]'.",
    )
    e.add_argument("field", metavar="FIELD", help="field .npz path or shipped scenario name")
    e.add_argument("--format", required=True, choices=EXPORT_FORMATS, help="output format")
    e.add_argument(
        "--out", required=True, type=Path, metavar="FILE", help="output file (.nc, .zarr)"
    )
    e.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    # numpy and xarray: imported when the command runs
    from quadgsl.plume.export import export_field

    A.check_output(args.out, "--out", "dir" if args.format == "zarr" else "file")
    res = export_field(args.field, args.out, args.format)
    if args.json:
        print_json(res)
    else:
        print(
            f"wrote {res['out']} ({res['format']}, {res['engine']}): {', '.join(res['variables'])}"
        )
    return 0
