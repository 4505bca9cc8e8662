#!/usr/bin/env python
"""Time a field build: a 15 m x 15 m obstacle scenario, 300 s of plume (wind + filaments + grids).

Target: the layered (height-aware) build <= 120 s on one core. The scenario is a shipped training
map (default train_00, its duration raised to 300 s). Two builds in the same run:

- ``layered``: the default build of ``quadgsl fields build`` (the layers of
  :mod:`quadgsl.plume.air3d`, the default FieldParams);
- ``flat``: the single 2-D solve with every obstacle at full height (the solver at the same cell)
  and the three concentration levels 0.1, 0.3, 0.6 m, the build before the air had layers.

The ratio layered / flat is printed beside the absolute figures. Wall-clock and CPU (process)
seconds are both reported: on a shared machine the CPU time is the one-core cost. Run
single-threaded for an honest one-core figure:
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_plume_build.py``.

Usage: ``python benchmarks/bench_plume_build.py [--scenario train_00] [--duration 300] [--seed 0]
[--only layered|flat]``. Prints a table and one JSON object (last line).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import tempfile
import time
from typing import Any


def _build(sc: Any, seed: int, layered: bool) -> dict[str, Any]:
    """Time the wind solve and the filaments + grids of one build of ``sc``."""
    from quadgsl.plume.field import build_field
    from quadgsl.plume.fieldbuild import FieldParams, default_wind
    from quadgsl.plume.wind import solve_for_scenario

    p = FieldParams() if layered else FieldParams(z_levels=(0.1, 0.3, 0.6), wind_z_levels=(0.3,))
    c0, t0 = time.process_time(), time.perf_counter()
    if layered:
        wind, _ = default_wind(sc, p, seed, progress=False)
        n_layers = len(wind.layers)  # type: ignore[attr-defined]
    else:
        wind = solve_for_scenario(
            sc, resolution=p.wind_cell, output_dt=p.wind_dt, seed=seed, progress=False
        )
        n_layers = 1
    t_wind, c_wind = time.perf_counter() - t0, time.process_time() - c0
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "f.npz")
        c1, t1 = time.process_time(), time.perf_counter()
        build_field(sc, out, seed=seed, wind=wind, params=p, progress=False, wind_model="bench")
        t_fil, c_fil = time.perf_counter() - t1, time.process_time() - c1
        size = os.path.getsize(out)
    return {
        "layers": n_layers, "wind_s": round(t_wind, 2), "filaments_and_grids_s": round(t_fil, 2),
        "total_s": round(t_wind + t_fil, 2), "wind_cpu_s": round(c_wind, 2),
        "filaments_and_grids_cpu_s": round(c_fil, 2), "total_cpu_s": round(c_wind + c_fil, 2),
        "file_bytes": size,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--scenario", default="train_00", help="scenario name or TOML path (default train_00)"
    )
    ap.add_argument("--duration", type=float, default=300.0, help="simulated seconds (default 300)")
    ap.add_argument("--seed", type=int, default=0, help="random seed")
    ap.add_argument("--only", choices=("layered", "flat"), default=None, help="run one build")
    args = ap.parse_args()

    from quadgsl.scenario import load_scenario

    sc = dataclasses.replace(load_scenario(args.scenario), duration_s=args.duration)
    res: dict[str, Any] = {
        "scenario": sc.name, "obstacles": len(sc.obstacles), "size_m": list(sc.size),
        "duration_s": sc.duration_s,
    }  # fmt: skip
    for kind in ("layered", "flat"):
        if args.only in (None, kind):
            res[kind] = _build(sc, args.seed, kind == "layered")
    if "layered" in res:
        res["target_cpu_s"] = 120.0
        res["meets_target"] = res["layered"]["total_cpu_s"] <= 120.0
    if "layered" in res and "flat" in res:
        res["ratio_cpu_layered_over_flat"] = round(
            res["layered"]["total_cpu_s"] / res["flat"]["total_cpu_s"], 2
        )
    res["cpu_count"] = os.cpu_count()
    res["load_avg_1min"] = round(os.getloadavg()[0], 2)
    for k, v in res.items():
        print(f"{k:>28}: {v}")
    print(json.dumps(res))


if __name__ == "__main__":
    main()
