"""``quadgsl/GasSearchGrid-v0``: one grid gas-source search as a Gymnasium environment.

:class:`GasSearchGridEnv` is :class:`quadgsl.search.gym_env.GasSearchEnv` (the scalar B = 1 grid
search: observation window, axes, headings, ``action_mask`` described there) built from
keyword arguments that name scenarios, plus ``render_mode`` ``"rgb_array"`` / ``"human"``
(``render.py``). :func:`grid_setup` checks the kwargs for it and for ``vector.GridVectorEnv``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.envs.render import GridRenderer, fallback_render_mode
from quadgsl.search.env import EnvConfig
from quadgsl.search.gym_env import GasSearchEnv
from quadgsl.search.maps import GridMaps, cache_dir, load_maps
from quadgsl.search.obs import OBS_DTYPES, ObsConfig
from quadgsl.search.run_folder import MAX_SEED
from quadgsl.search.sensing import sensing_height

#: the sensing models the environment accepts: ``ideal`` (the cell's field value at the source
#: height) or ``robot`` (the e-nose height, the scenario's gas sensor with noise and dynamics and
#: the anemometer with noise: ``quadgsl.search.sensing``, the DQN's training and evaluation mode).
SENSING_MODELS = ("ideal", "robot")
#: the keyword arguments of ``gym.make("quadgsl/GasSearchGrid-v0", ...)``.
ENV_KWARGS = (
    "scenarios",
    "sensing",
    "obs_dtype",
    "max_steps",
    "render_mode",
    "transforms",
    "window",
)
#: the default scenario: the first shipped training field.
DEFAULT_SCENARIOS = ("train_00",)
#: the resolvers of ``"prefix:argument"`` scenario specs (``synthetic:empty``, ``synthetic:boxes``,
#: ``family:NAME:SEED[:INDEX]``); any other spec is a shipped name or a scenario/field file path
#: (``load_maps``).
SCENARIO_PREFIXES = ("synthetic", "family")
#: the largest map index of a ``family:`` spec (one spec builds one field).
MAX_FAMILY_INDEX = 999


@dataclass(frozen=True)
class GridSetup:
    """What one grid environment (single or vector) is built from."""

    maps: list[GridMaps]
    config: EnvConfig
    obs_config: ObsConfig
    transforms: bool


def family_scenario_file(spec: str) -> Path:
    """The scenario TOML of a ``family:NAME:SEED[:INDEX]`` spec: map ``INDEX`` (default 0) of
    ``quadgsl fields generate --family NAME --seed SEED``, named ``{prefix}_s{SEED}_{INDEX:02d}``
    and written once into the cache (``cache_dir()/scenarios``); its field is built on first use
    like any scenario's (minutes: a 20-30 m ``large`` map several)."""
    from quadgsl.scenario import save_scenario
    from quadgsl.scenario.family_registry import get_family

    parts = spec.split(":")
    if len(parts) not in (3, 4) or parts[0] != "family":
        raise QuadgslError(f"{spec!r} is not family:NAME:SEED[:INDEX]")
    family = get_family(parts[1])
    try:
        seed = int(parts[2])
        index = int(parts[3]) if len(parts) == 4 else 0
    except ValueError:
        raise QuadgslError(
            f"{spec!r}: SEED and INDEX of family:NAME:SEED[:INDEX] must be integers"
        ) from None
    if not 0 <= seed <= MAX_SEED:
        raise QuadgslError(f"{spec!r}: SEED must be in [0, 2**63-1], got {seed}")
    if not 0 <= index <= MAX_FAMILY_INDEX:
        raise QuadgslError(f"{spec!r}: INDEX must be in [0, {MAX_FAMILY_INDEX}], got {index}")
    sc = family.generate(seed, index + 1, f"{family.prefix}_s{seed}")[index]
    path = cache_dir() / "scenarios" / f"{sc.name}.toml"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        save_scenario(sc, path)
    return path


def resolve_scenarios(
    scenarios: str | GridMaps | Sequence[str | GridMaps], z: float | None = None
) -> list[GridMaps]:
    """Grid maps of the ``scenarios`` kwarg: one spec or a sequence of specs, fields sampled at
    height ``z`` m (None: the source height; a :class:`GridMaps` is taken as it is).

    A spec is a shipped scenario name (``train_00``), a scenario ``.toml`` or field ``.npz``
    path, ``"synthetic:empty"`` / ``"synthetic:boxes"``, ``"family:NAME:SEED[:INDEX]"``
    (:func:`family_scenario_file`), or a :class:`GridMaps`. Specs of the form
    ``"prefix:argument"`` are dispatched on the prefix (:data:`SCENARIO_PREFIXES`)."""
    items = [scenarios] if isinstance(scenarios, str | GridMaps) else list(scenarios)
    if not items:
        raise QuadgslError("scenarios: empty list (give a shipped name, a file path or synthetic:)")
    out = []
    for item in items:
        if isinstance(item, GridMaps):
            out.append(item)
            continue
        if not isinstance(item, str):
            raise QuadgslError(f"scenarios: {item!r} is not a scenario name, path or GridMaps")
        prefix = item.split(":", 1)[0] if ":" in item and not item.startswith("/") else None
        if prefix is not None and len(prefix) > 1 and prefix not in SCENARIO_PREFIXES:
            raise QuadgslError(
                f"scenarios: unknown spec prefix {prefix!r} in {item!r} "
                f"(allowed: {', '.join(p + ':' for p in SCENARIO_PREFIXES)})"
            )
        try:
            if prefix == "family":
                out.append(load_maps(str(family_scenario_file(item)), z=z))
            else:
                out.append(load_maps(item, z=z))
        except QuadgslError as exc:
            raise QuadgslError(f"scenarios: {exc}") from None
    return out


def grid_setup(
    scenarios: str | GridMaps | Sequence[str | GridMaps] = DEFAULT_SCENARIOS,
    sensing: str = "ideal",
    obs_dtype: str = "float32",
    max_steps: int = EnvConfig().max_steps,
    transforms: bool = True,
    window: int = ObsConfig().window,
) -> GridSetup:
    """Check the environment kwargs and build the :class:`GridSetup` (the maps sampled at the
    sensing mode's height: the e-nose for ``robot``)."""
    if sensing not in SENSING_MODELS:
        raise QuadgslError(f"sensing: {sensing!r} is not one of {SENSING_MODELS}")
    if obs_dtype not in OBS_DTYPES:
        raise QuadgslError(f"obs_dtype: {obs_dtype!r} is not one of {OBS_DTYPES}")
    if int(max_steps) < 1:
        raise QuadgslError(f"max_steps: must be ≥ 1, got {max_steps}")
    obs = ObsConfig(window=int(window), dtype=obs_dtype)
    cfg = replace(EnvConfig(), max_steps=int(max_steps), sensing=sensing)
    maps = resolve_scenarios(scenarios, z=sensing_height(sensing))
    return GridSetup(maps, cfg, obs, bool(transforms))


def check_kwargs(unknown: dict[str, Any]) -> None:
    """Refuse keyword arguments the environments do not take."""
    if unknown:
        raise QuadgslError(
            f"unknown environment kwarg(s) {sorted(unknown)}; expected some of {list(ENV_KWARGS)}"
        )


class GasSearchGridEnv(GasSearchEnv):
    """``quadgsl/GasSearchGrid-v0``: kwargs as in :func:`grid_setup` plus ``render_mode``
    (``"rgb_array"``, or ``"human"``: a window; where there is no display the environment
    warns once and renders ``"rgb_array"`` frames, ``render_mode`` says which)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 8}  # noqa: RUF012

    def __init__(
        self,
        scenarios: str | GridMaps | Sequence[str | GridMaps] = DEFAULT_SCENARIOS,
        sensing: str = "ideal",
        obs_dtype: str = "float32",
        max_steps: int = EnvConfig().max_steps,
        render_mode: str | None = None,
        transforms: bool = True,
        window: int = ObsConfig().window,
        **unknown: Any,
    ) -> None:
        check_kwargs(unknown)
        self.setup = s = grid_setup(scenarios, sensing, obs_dtype, max_steps, transforms, window)
        mode = fallback_render_mode(render_mode)
        super().__init__(s.maps, s.config, s.obs_config, s.transforms, mode)
        self._renderer: GridRenderer | None = None

    def render(self) -> np.ndarray | None:
        """``rgb_array``: an ``(H, W, 3)`` uint8 image, north up (see ``render.GridRenderer``);
        ``human``: the same image shown in a window."""
        if self.render_mode is None or not self._started:
            return None
        if self._renderer is None:
            self._renderer = GridRenderer(self.render_mode)
        st = self._grid.stack
        f = self._frame()
        conc = st.conc[self._m, f].reshape(-1)[self._orig].reshape(self._S, self._S)
        occ = st.occ_tf[self._m, self._k]
        return self._renderer.draw(occ, conc, self._trail, (self._sy, self._sx))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
