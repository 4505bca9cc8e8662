"""GADEN's YAML parameter files: reading them and the simulation's values in SI units.

ROS parameter files nest their values under node and ``ros__parameters`` tables, and GADEN's launch
files substitute ``$(var ...)`` expressions; :func:`find_key` looks a key up at any depth and counts
an unsubstituted value as absent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from quadgsl import QuadgslError
from quadgsl.scenario.gases import GAS_TABLE, gas, gas_by_gaden_id

#: GADEN gas ids (gas_type) and the quadgsl gas of each (every GADEN gas type).
GAS_IDS: dict[int, str] = {g.gaden_id: g.name for g in GAS_TABLE.values()}

#: Coarsest GADEN ``cell_size`` accepted (m): GADEN's environments use 0.05–0.2 m cells.
MAX_CELL_SIZE = 2.0

#: GADEN's defaults (its example configurations) of the simulation values, in GADEN's units.
SIM_DEFAULTS: dict[str, Any] = {
    "sim_time": 300.0, "time_step": 0.1, "num_filaments_sec": 10.0, "variable_rate": True,
    "ppm_filament_center": 10.0, "filament_initial_std": 10.0, "filament_growth_gamma": 10.0,
    "filament_noise_std": 0.02, "gas_type": 0, "temperature": None,
}  # fmt: skip

#: Simulation values that must be positive.
_POSITIVE = (
    "sim_time",
    "time_step",
    "num_filaments_sec",
    "ppm_filament_center",
    "filament_initial_std",
)


@dataclass(frozen=True)
class GadenSimulation:
    """The values read from ``simulations/NAME.yaml`` (SI units; GADEN's cm converted)."""

    source: tuple[float, float, float]
    sim_time: float
    time_step: float
    num_filaments_sec: float
    variable_rate: bool
    ppm_filament_center: float
    filament_initial_std: float  # m
    filament_growth_gamma: float  # m²/s
    filament_noise_std: float  # m
    gas: str
    temperature: float | None
    wind_sim_path: str | None
    defaulted: tuple[str, ...]


def load_yaml(path: Path) -> dict[str, Any]:
    """Parse a YAML file into a dict; errors name the file."""
    if not path.is_file():
        raise QuadgslError(f"{path}: file not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise QuadgslError(f"{path}: malformed YAML: {str(exc).splitlines()[0]}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise QuadgslError(f"{path}: expected a YAML mapping at the top level")
    return data


def _is_unset(v: Any) -> bool:
    return isinstance(v, str) and "$(" in v


def find_key(data: Any, key: str) -> Any:
    """The first value of ``key`` anywhere in nested mappings (ROS parameter files nest them), or
    None; ``$(var ...)`` substitutions count as absent."""
    if isinstance(data, dict):
        if key in data and not _is_unset(data[key]):
            return data[key]
        for v in data.values():
            r = find_key(v, key)
            if r is not None:
                return r
    return None


def as_number(path: Path, key: str, v: Any) -> float:
    """``v`` as a finite float (numbers or numeric strings); anything else names ``path`` and
    ``key``."""
    try:
        x = float(v) if not isinstance(v, bool) else math.nan
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise QuadgslError(f"{path}: {key}: expected a finite number, got {v!r}")
    return x


def cell_size(preproc: dict[str, Any], path: Path) -> float | None:
    """GADEN's ``cell_size`` (m) of preproc_params.yaml: None when absent; a value that is not a
    positive finite number of at most :data:`MAX_CELL_SIZE` m raises naming the file."""
    v = find_key(preproc, "cell_size")
    if v is None:
        return None
    c = as_number(path, "cell_size", v)
    if not 0 < c <= MAX_CELL_SIZE:
        raise QuadgslError(f"{path}: cell_size: must be in (0, {MAX_CELL_SIZE:g}] m, got {v!r}")
    return c


def _source_position(
    sim: dict[str, Any], gparams: dict[str, Any], path: Path
) -> tuple[float, float, float]:
    """``source_x/y/z`` of the simulation, else ``source_position_x/y/z`` of gaden_params.yaml."""
    src = []
    for k in ("source_x", "source_y", "source_z"):
        v = find_key(sim, k)
        if v is None:
            v = find_key(gparams, k.replace("source_", "source_position_"))
        if v is None:
            raise QuadgslError(f"{path}: missing key {k}")
        src.append(as_number(path, k, v))
    return src[0], src[1], src[2]


def _sim_values(
    sim: dict[str, Any], gparams: dict[str, Any], path: Path, gparams_path: Path
) -> tuple[dict[str, Any], list[str]]:
    """The :data:`SIM_DEFAULTS` keys from the simulation, else gaden_params.yaml, else the default
    (listed in the second item)."""
    defaulted: list[str] = []
    vals: dict[str, Any] = {}
    for k, d in SIM_DEFAULTS.items():
        v = find_key(sim, k)
        where = path
        if v is None:
            v = find_key(gparams, k)
            where = gparams_path
        if v is None:
            defaulted.append(k)
            vals[k] = d
            continue
        if k == "variable_rate":
            vals[k] = v if isinstance(v, bool) else str(v).lower() in ("true", "1", "yes")
        elif k == "gas_type":
            vals[k] = v
        else:
            vals[k] = as_number(where, k, v)
    return vals, defaulted


def _gas_name(path: Path, gas_v: Any) -> str:
    """The quadgsl gas of GADEN's ``gas_type``: an id (0..13) or a gas name (GADEN's spelling or
    quadgsl's, :func:`quadgsl.scenario.gases.gas`)."""
    try:
        if isinstance(gas_v, str) and not gas_v.strip().lstrip("-").isdigit():
            return gas(gas_v).name
        if isinstance(gas_v, bool) or float(gas_v) != int(float(gas_v)):
            raise QuadgslError(f"gas_type {gas_v!r} is not an integer id")
        return gas_by_gaden_id(int(float(gas_v))).name
    except QuadgslError as exc:
        raise QuadgslError(f"{path}: gas_type: {exc}") from None
    except (TypeError, ValueError):
        raise QuadgslError(
            f"{path}: gas_type: expected a GADEN gas id or name, got {gas_v!r}"
        ) from None


def read_simulation(scenario_dir: Path, name: str) -> GadenSimulation:
    """Read ``simulations/NAME.yaml`` (falling back to ``params/gaden_params.yaml`` for the filament
    parameters). Missing source keys → ``QuadgslError`` naming the file and the key."""
    path = scenario_dir / "simulations" / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in (scenario_dir / "simulations").glob("*.yaml"))
        raise QuadgslError(f"{path}: simulation not found (have: {', '.join(known) or 'none'})")
    sim = load_yaml(path)
    gparams_path = scenario_dir / "params" / "gaden_params.yaml"
    gparams = load_yaml(gparams_path) if gparams_path.is_file() else {}
    source = _source_position(sim, gparams, path)
    vals, defaulted = _sim_values(sim, gparams, path, gparams_path)
    gas = _gas_name(path, vals["gas_type"])
    for k in _POSITIVE:
        if not vals[k] > 0:
            raise QuadgslError(f"{path}: {k}: must be positive, got {vals[k]}")
    wsp = find_key(sim, "wind_sim_path")
    return GadenSimulation(
        source=source,
        sim_time=vals["sim_time"],
        time_step=vals["time_step"],
        num_filaments_sec=vals["num_filaments_sec"],
        variable_rate=bool(vals["variable_rate"]),
        ppm_filament_center=vals["ppm_filament_center"],
        filament_initial_std=vals["filament_initial_std"] / 100.0,  # cm → m
        filament_growth_gamma=vals["filament_growth_gamma"] * 1e-4,  # cm²/s → m²/s
        filament_noise_std=vals["filament_noise_std"],
        gas=gas,
        temperature=vals["temperature"],
        wind_sim_path=str(wsp) if wsp is not None else None,
        defaulted=tuple(defaulted),
    )
