"""One end-to-end mission run and its outputs on disk: plots (trajectory on the time-mean
concentration map, distance to the source, concentration), the mission log ``mission.npz`` and
``metrics.json``. Used by ``quadgsl run`` / ``quadgsl demo`` and the benchmarks."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.io import atomic_write
from quadgsl.sim.mission import (
    MissionConfig,
    MissionResult,
    MissionSetup,
    prepare_mission,
    run_mission,
)

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def _coerce(name: str, annotation: str, raw: Any) -> Any:
    """``raw`` (a ``--set`` string or a TOML value) as the type named by ``annotation``."""
    optional = "None" in annotation
    if isinstance(raw, str) and optional and raw.strip().lower() in ("none", ""):
        return None
    if annotation.startswith("str"):
        return str(raw).strip()
    try:
        if annotation.startswith("bool"):
            if isinstance(raw, bool):
                return raw
            low = str(raw).strip().lower()
            if low in _TRUE + _FALSE:
                return low in _TRUE
            raise ValueError
        if annotation.startswith("str"):
            return str(raw)
        if annotation.startswith("int"):
            if isinstance(raw, float) and not raw.is_integer():
                raise ValueError
            return int(raw)
        return float(raw)
    except (TypeError, ValueError):
        raise QuadgslError(f"mission.{name}: expected {annotation}, got {raw!r}") from None


def mission_config(
    values: Mapping[str, Any] | None = None,
    max_steps: int | None = None,
    rough: bool = False,
    base: MissionConfig | None = None,
) -> MissionConfig:
    """A MissionConfig with ``values`` (field name → value, e.g. ``{"speed": "0.15"}``) replaced;
    ``max_steps`` and ``rough`` (impose rough ground) as the command-line flags give them.
    QuadgslError for an unknown name, a value of the wrong type or ``max_steps < 1``."""
    cfg = base or MissionConfig(rough_default=rough)
    if rough:
        cfg = dataclasses.replace(cfg, rough_default=True)
    types = {f.name: str(f.type) for f in dataclasses.fields(MissionConfig)}
    changes: dict[str, Any] = {}
    for name, raw in (values or {}).items():
        if name not in types:
            raise QuadgslError(
                f"unknown mission parameter mission.{name}; valid names: "
                + ", ".join(f"mission.{n}" for n in types)
            )
        changes[name] = _coerce(name, types[name], raw)
    if max_steps is not None:
        changes["max_steps"] = max_steps
    if changes.get("max_steps", cfg.max_steps) < 1:
        raise QuadgslError(f"--max-steps must be at least 1, got {changes['max_steps']}")
    return dataclasses.replace(cfg, **changes) if changes else cfg


def run_and_save(
    scenario: str,
    policy: str,
    start: str,
    seed: int,
    out_dir: str | Path | None,
    video: str | Path | None,
    max_steps: int | None = None,
    progress: bool = True,
    prefix: str = "",
    rough: bool = False,
    mission: Mapping[str, Any] | None = None,
    controller_config: Any = None,
    robot_params: Any = None,
) -> tuple[MissionResult, dict[str, Any], dict[str, str]]:
    """Validate, run one mission and write its outputs. Returns ``(result, metrics, files)`` where
    ``files`` maps an output kind to its path. ``mission``: MissionConfig overrides by field name;
    ``controller_config``: the walking controller's ControllerConfig (None: the default);
    ``robot_params``: the robot's RobotParams (None: the default)."""
    cfg = mission_config(mission, max_steps, rough)
    setup = prepare_mission(scenario, policy, start, cfg, robot_params=robot_params)
    result = run_mission(
        setup, seed=seed, video=video, progress=progress, controller_config=controller_config
    )
    files: dict[str, str] = {}
    if video:
        files["video"] = str(video)
    if out_dir is not None:
        files.update(save_outputs(setup, result, Path(out_dir), prefix))
    metrics = result.metrics()
    metrics["files"] = files
    return result, metrics, files


def save_outputs(
    setup: MissionSetup, result: MissionResult, out: Path, prefix: str = ""
) -> dict[str, str]:
    """Plots (trajectory on the time-mean concentration map, distance, concentration), the mission
    log ``mission.npz`` and ``metrics.json`` into ``out``; returns their paths by kind."""
    # matplotlib: only when plots are written
    from quadgsl.sim import plots

    out.mkdir(parents=True, exist_ok=True)
    maps = setup.maps
    first, _ = maps.loop_frames
    conc_mean = maps.concentration[first:].mean(axis=0)
    title = f"{result.scenario} · {result.policy} · start {setup.start_name} · " + (
        "found" if result.success else f"failed ({result.reason})"
    )
    src = np.asarray(result.source_xyz, dtype=float)
    files = {
        "trajectory": plots.plot_trajectory(
            out / f"{prefix}trajectory.png",
            conc_mean,
            setup.occupancy,
            maps.cell,
            result.log_xyz[:, :2],
            result.cells,
            src[:2],
            title=title,
            rough_region=rough_region(setup.scenario, setup.cfg),
        ),
        "distance": plots.plot_distance(
            out / f"{prefix}distance.png",
            result.log_t,
            np.hypot(result.log_xyz[:, 0] - src[0], result.log_xyz[:, 1] - src[1]),
            success_radius=maps.cell * 1.5,
            title=title,
        ),
        "concentration": plots.plot_concentration(
            out / f"{prefix}concentration.png",
            result.sample_t,
            result.sample_gas,
            result.cell_t,
            result.cell_gas,
            unit=result.gas_unit,
            title=title,
        ),
        "log": result.save_npz(out / f"{prefix}mission.npz"),
    }
    metrics_path = out / f"{prefix}metrics.json"
    with atomic_write(metrics_path, "w") as fh:
        json.dump(result.metrics(), fh, indent=2)
    files["metrics"] = metrics_path
    return {k: str(v) for k, v in files.items()}


def rough_region(scenario: Any, cfg: MissionConfig) -> tuple[float, float, float, float] | None:
    """The rectangle ``(x0, y0, x1, y1)`` (m, world frame) of uneven ground to outline on the map
    (None when the map is flat)."""
    tp = getattr(scenario, "terrain", None)
    whole = (0.0, 0.0, float(scenario.size[0]), float(scenario.size[1]))
    if tp is None or tp.kind != "rough":
        return whole if cfg.rough_default and tp is None else None
    if tp.region is None:
        return whole
    x0, y0, x1, y1 = map(float, tp.region)
    return (x0, y0, x1, y1)
