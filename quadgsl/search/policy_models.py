"""Window policies backed by a scoring model: the DQN (torch), an ONNX export and an SB3 model.

Each scores a batch of windows ``(B, 5, N, N)`` float32 → ``(B, 8)`` (Q-values or logits, one per
heading) and picks the best allowed heading with
:func:`quadgsl.search.policy_specs.masked_argmax`: the mask is never part of the model.

ONNX metadata (``metadata_props``, written by ``quadgsl export onnx``), all strings:

- ``quadgsl.format``: :data:`ONNX_FORMAT`,
- ``quadgsl.obs_config`` / ``quadgsl.env_config``: JSON of the ObsConfig / EnvConfig the network
  was trained with (window, channel scales, storage dtype; episode settings),
- ``quadgsl.window``: the window side N,
- ``quadgsl.channels``: the channel names in order (:data:`CHANNEL_NAMES`),
- ``quadgsl.headings``: JSON ``[[dx, dy], ...]`` of headings 0..7 (:data:`HEADING_STEPS`:
  0 = east, counter-clockwise in 45° steps, x east, y north),
- ``quadgsl.mask``: how the mask is applied (:data:`MASK_RULE`).

The graph: input ``obs`` ``(B, 5, N, N)`` float32, output ``q`` ``(B, 8)``.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.search.env import EnvConfig
from quadgsl.search.maps import HEADING_STEPS
from quadgsl.search.obs import N_CHANNELS, ObsConfig
from quadgsl.search.policy_specs import masked_argmax

ONNX_FORMAT = "quadgsl-policy-onnx-1"
CHANNEL_NAMES = ("visits", "obstacle", "concentration", "wind_x", "wind_y")
MASK_RULE = (
    "outside the graph: argmax of q over the allowed headings (all eight when none is allowed)"
)
_ONNX_KEYS = ("format", "obs_config", "env_config", "window", "channels", "headings")


class ScoringPolicy:
    """A :class:`~quadgsl.search.policy_specs.Policy` from per-heading scores (stateless)."""

    name: str = "scoring"
    #: the observation settings the model expects, and its training environment when known.
    obs_cfg: ObsConfig = ObsConfig()
    env_cfg: EnvConfig | None = None

    @property
    def obs_config(self) -> ObsConfig:
        return self.obs_cfg

    def scores(self, obs: np.ndarray) -> np.ndarray:
        """``(B, 8)`` scores of ``(B, 5, N, N)`` float32 windows."""
        raise NotImplementedError

    def reset(self, info: Mapping[str, Any]) -> None:
        pass

    def act(self, obs: np.ndarray, mask: np.ndarray) -> int:
        return int(masked_argmax(self.scores(obs[None])[0], mask))


class DQNScorer(ScoringPolicy):
    """The Q-network of a DQN checkpoint."""

    def __init__(
        self, net: Any, obs_cfg: ObsConfig, env_cfg: EnvConfig | None, name: str = "dqn"
    ) -> None:
        self.net, self.obs_cfg, self.env_cfg, self.name = net, obs_cfg, env_cfg, name
        #: the checkpoint file the network was loaded from (set by the loader).
        self.checkpoint: str | None = None

    def scores(self, obs: np.ndarray) -> np.ndarray:
        import torch  # only a DQN policy needs torch

        with torch.no_grad():
            q: np.ndarray = self.net(torch.from_numpy(obs)).numpy()
        return q


# ------------------------------------------------------------------------------------- ONNX
def onnx_metadata(obs_cfg: ObsConfig, env_cfg: EnvConfig) -> dict[str, str]:
    """The ``metadata_props`` ``quadgsl export onnx`` writes (module docstring)."""
    return {
        "quadgsl.format": ONNX_FORMAT,
        "quadgsl.obs_config": json.dumps(obs_cfg.to_dict()),
        "quadgsl.env_config": json.dumps(env_cfg.to_dict()),
        "quadgsl.window": str(obs_cfg.window),
        "quadgsl.channels": ",".join(CHANNEL_NAMES),
        "quadgsl.headings": json.dumps(HEADING_STEPS.tolist()),
        "quadgsl.mask": MASK_RULE,
    }


def read_onnx_metadata(meta: Mapping[str, str], path: Path) -> tuple[ObsConfig, EnvConfig]:
    """The configs an ONNX model's metadata declares; a model without our metadata, with other
    channels or another heading convention raises QuadgslError naming what was expected."""
    missing = [f"quadgsl.{k}" for k in _ONNX_KEYS if f"quadgsl.{k}" not in meta]
    if missing:
        raise QuadgslError(
            f"ONNX model {path} lacks the quadgsl metadata {', '.join(missing)}: expected a "
            "model written by `quadgsl export onnx` (metadata_props quadgsl.*)"
        )
    if meta["quadgsl.format"] != ONNX_FORMAT:
        raise QuadgslError(
            f"ONNX model {path}: quadgsl.format is {meta['quadgsl.format']!r}, "
            f"expected {ONNX_FORMAT!r}"
        )
    if meta["quadgsl.channels"] != ",".join(CHANNEL_NAMES):
        raise QuadgslError(
            f"ONNX model {path}: channels {meta['quadgsl.channels']!r}, "
            f"expected {','.join(CHANNEL_NAMES)!r}"
        )
    if json.loads(meta["quadgsl.headings"]) != HEADING_STEPS.tolist():
        raise QuadgslError(
            f"ONNX model {path}: headings {meta['quadgsl.headings']}, expected "
            f"{HEADING_STEPS.tolist()} (0 = east, counter-clockwise)"
        )
    obs_cfg = ObsConfig.from_dict(json.loads(meta["quadgsl.obs_config"]))
    if str(obs_cfg.window) != meta["quadgsl.window"]:
        raise QuadgslError(
            f"ONNX model {path}: quadgsl.window {meta['quadgsl.window']} disagrees with "
            f"quadgsl.obs_config (window {obs_cfg.window})"
        )
    return obs_cfg, EnvConfig.from_dict(json.loads(meta["quadgsl.env_config"]))


class OnnxPolicy(ScoringPolicy):
    """``onnx:PATH``: an exported DQN run with onnxruntime (CPU)."""

    def __init__(self, path: str | Path, name: str | None = None) -> None:
        import onnxruntime as ort  # slow to import: loaded only for onnx: policies

        self.path = Path(path)
        self.name = name or f"onnx:{path}"
        if not self.path.is_file():
            raise QuadgslError(f"ONNX model {self.path} does not exist")
        try:
            self.session = ort.InferenceSession(str(self.path), providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise QuadgslError(f"cannot load ONNX model {self.path}: {exc}") from exc
        meta = self.session.get_modelmeta().custom_metadata_map
        self.obs_cfg, self.env_cfg = read_onnx_metadata(meta, self.path)
        n = self.obs_cfg.window
        inputs = {i.name: i.shape for i in self.session.get_inputs()}
        shape = inputs.get("obs")
        c = self.obs_cfg.n_channels
        if shape is None or list(shape[1:]) != [c, n, n]:
            raise QuadgslError(
                f"ONNX model {self.path}: input 'obs' has shape {shape}, expected "
                f"[batch, {c}, {n}, {n}] (quadgsl.window {n})"
            )

    def scores(self, obs: np.ndarray) -> np.ndarray:
        q: np.ndarray = self.session.run(["q"], {"obs": np.ascontiguousarray(obs, np.float32)})[0]
        return q


# -------------------------------------------------------------------------------------- SB3
def _sb3_algorithm(path: Path) -> Any:
    """The SB3 algorithm class that saved ``path`` (from the policy class in its ``data``)."""
    try:
        import stable_baselines3 as sb3  # optional dependency, needed only for sb3: policies
    except ImportError as exc:
        raise QuadgslError(
            f"policy sb3:{path} needs stable-baselines3 (pip install stable-baselines3)"
        ) from exc
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise QuadgslError(
            f"{path} is not a saved stable-baselines3 model (a .zip with 'data'): {exc}"
        ) from exc
    module = str(data.get("policy_class", {}).get("__module__", ""))
    algos = {"dqn": sb3.DQN, "ppo": sb3.PPO, "a2c": sb3.A2C}
    for key, algo in algos.items():
        if f".{key}." in module:
            return algo
    if module.endswith("common.policies"):  # actor-critic policies: PPO loads A2C models too
        return sb3.PPO
    raise QuadgslError(
        f"{path}: policy class module {module!r}; expected a DQN, PPO or A2C model of "
        "stable-baselines3"
    )


class SB3Policy(ScoringPolicy):
    """``sb3:PATH``: Q-values (DQN) or action logits (PPO/A2C) of a saved SB3 model."""

    def __init__(self, path: str | Path, name: str | None = None) -> None:
        self.path = Path(path)
        self.name = name or f"sb3:{path}"
        if not self.path.is_file() and self.path.with_name(self.path.name + ".zip").is_file():
            self.path = self.path.with_name(self.path.name + ".zip")  # as SB3's own load() does
        if not self.path.is_file():
            raise QuadgslError(f"SB3 model {self.path} does not exist")
        self.model = _sb3_algorithm(self.path).load(str(self.path), device="cpu")
        self.obs_cfg = self._check_spaces()

    def _check_spaces(self) -> ObsConfig:
        """Our ObsConfig for the model's observation space; another space raises."""
        space, actions = self.model.observation_space, self.model.action_space
        shape = tuple(getattr(space, "shape", None) or ())
        n = shape[-1] if len(shape) == 3 else 0
        ok = (
            type(space).__name__ == "Box"
            and shape == (N_CHANNELS, n, n)
            and n >= 3
            and n % 2 == 1
            and str(space.dtype) in ("float16", "float32")
        )
        if not ok:
            raise QuadgslError(
                f"SB3 model {self.path}: observation space {space}, expected a Box "
                f"({N_CHANNELS}, N, N) float16/float32 with N odd (GasSearchEnv's window)"
            )
        if type(actions).__name__ != "Discrete" or int(actions.n) != 8:
            raise QuadgslError(
                f"SB3 model {self.path}: action space {actions}, expected Discrete(8)"
            )
        return ObsConfig(window=n, dtype=str(space.dtype))

    def scores(self, obs: np.ndarray) -> np.ndarray:
        import torch  # stable-baselines3 models are torch modules

        policy = self.model.policy
        obs_t, _ = policy.obs_to_tensor(np.asarray(obs, dtype=np.float32))
        with torch.no_grad():
            if hasattr(policy, "q_net"):
                out = policy.q_net(obs_t)
            else:
                out = policy.get_distribution(obs_t).distribution.logits
        q: np.ndarray = out.cpu().numpy()
        return q
