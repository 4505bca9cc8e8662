"""The DQN checkpoint format (``quadgsl-dqn-1``): what ``policy.pt`` and ``checkpoint.pt`` hold.

A *policy* checkpoint is a dict of plain types and tensors (loadable with
``torch.load(weights_only=True)``):

- ``format``: ``"quadgsl-dqn-1"``,
- ``model``: the network's ``state_dict``,
- ``net_config``, ``obs_config``, ``env_config``: the ``to_dict()`` of the
  :class:`~quadgsl.search.network.NetConfig`, :class:`~quadgsl.search.obs.ObsConfig` and
  :class:`~quadgsl.search.env.EnvConfig` the network was trained with,
- ``meta``: a JSON string (training steps, scenario names, evaluation figures).

A *training* checkpoint adds what resuming needs: ``target`` and ``optimizer`` state dicts,
``replay`` (the replay buffer's tensors), ``env_state`` (the environments' arrays as tensors),
``obs`` (the current observations), ``rng`` / ``env_rng`` (JSON bit-generator states),
``train_config`` (JSON of the ``DQNConfig``) and ``progress`` (JSON counters and log rows).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch

from quadgsl import QuadgslError
from quadgsl.io import atomic_path
from quadgsl.search.env import EnvConfig
from quadgsl.search.network import DuelingQNet, NetConfig
from quadgsl.search.obs import ObsConfig

CHECKPOINT_FORMAT = "quadgsl-dqn-1"
#: the keys a training checkpoint adds to a policy checkpoint.
TRAINING_KEYS = (
    "target",
    "optimizer",
    "replay",
    "env_state",
    "obs",
    "rng",
    "env_rng",
    "train_config",
    "progress",
)


def policy_payload(
    net: DuelingQNet,
    obs_cfg: ObsConfig,
    env_cfg: EnvConfig,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The small checkpoint a policy loads: weights + configs (plain types and tensors only)."""
    return {
        "format": CHECKPOINT_FORMAT,
        "model": {k: v.detach().clone() for k, v in net.state_dict().items()},
        "net_config": net.cfg.to_dict(),
        "obs_config": obs_cfg.to_dict(),
        "env_config": env_cfg.to_dict(),
        "meta": json.dumps(extra or {}),
    }


def save_torch(obj: dict[str, Any], path: Path) -> None:
    """``torch.save`` ``obj`` to ``path`` atomically."""
    with atomic_path(path, suffix=".pt") as tmp:
        try:
            torch.save(obj, tmp)
        except RuntimeError as exc:  # torch reports a failed write (a full disk) this way
            full = shutil.disk_usage(path.parent).free < 1 << 20
            code = errno.ENOSPC if full else errno.EIO
            why = os.strerror(code) if full else f"cannot write ({_first_line(exc)})"
            raise OSError(code, why, str(path)) from None


def np_to_torch(d: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """Arrays → tensors (contiguous copies where needed), for the ``env_state`` entry."""
    return {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in d.items()}


def _first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type name when the message is empty)."""
    lines = str(exc).strip().splitlines()
    return lines[0][:200] if lines else type(exc).__name__


#: the keys every checkpoint holds, with their types.
_POLICY_KEYS: dict[str, type] = {"model": dict, "net_config": dict, "obs_config": dict}


def _read(path: Path, what: str = "checkpoint") -> dict[str, Any]:
    """The checkpoint dict at ``path`` (``weights_only`` loading), its format and keys checked.

    A missing, empty, truncated or foreign file raises one QuadgslError naming ``path``."""
    if not path.exists():
        raise QuadgslError(f"{what} {path} does not exist")
    if path.is_dir():
        raise QuadgslError(f"{what} {path} is a folder, expected a .pt file")
    if path.stat().st_size == 0:
        raise QuadgslError(f"{what} {path} is empty (0 bytes)")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many kinds for a damaged file
        raise QuadgslError(f"{what} {path} cannot be read: {_first_line(exc)}") from None
    if not isinstance(ck, dict) or ck.get("format") != CHECKPOINT_FORMAT:
        raise QuadgslError(
            f"{what} {path} is not a quadgsl DQN checkpoint (format {CHECKPOINT_FORMAT})"
        )
    for key, kind in _POLICY_KEYS.items():
        if not isinstance(ck.get(key), kind):
            raise QuadgslError(f"{what} {path} is damaged: no {key} entry")
    return ck


def _check_finite(path: Path, state: dict[str, Any], entry: str) -> None:
    """QuadgslError naming the first tensor of ``state`` holding NaN or ±inf."""
    for name, value in state.items():
        bad = (
            isinstance(value, torch.Tensor)
            and value.is_floating_point()
            and not bool(torch.isfinite(value).all())
        )
        if bad:
            raise QuadgslError(
                f"checkpoint {path}: {entry} weight {name} holds NaN or infinite values"
            )


def load_policy_checkpoint(
    path: str | Path,
) -> tuple[DuelingQNet, ObsConfig, EnvConfig, dict[str, Any]]:
    """Load a policy or training checkpoint → ``(net (eval mode), obs_cfg, env_cfg, meta)``.

    A missing, empty or truncated file, a file that is not a quadgsl DQN checkpoint, one missing
    an entry, weights holding NaN/inf, or weights that do not fit the stored architecture raise
    QuadgslError."""
    path = Path(path)
    ck = _read(path)
    net_cfg = NetConfig.from_dict(ck["net_config"])
    obs_cfg = ObsConfig.from_dict(ck["obs_config"])
    if net_cfg.window != obs_cfg.window:
        raise QuadgslError(
            f"checkpoint {path}: network window {net_cfg.window} "
            f"≠ observation window {obs_cfg.window}"
        )
    if net_cfg.in_channels != obs_cfg.n_channels:
        raise QuadgslError(
            f"checkpoint {path}: network input channels {net_cfg.in_channels} "
            f"≠ observation channels {obs_cfg.n_channels}"
        )
    _check_finite(path, ck["model"], "model")
    try:
        net = DuelingQNet(net_cfg)
        net.load_state_dict(ck["model"])
    except (RuntimeError, ValueError, TypeError) as exc:
        raise QuadgslError(
            f"checkpoint {path}: weights do not match the architecture ({_first_line(exc)})"
        ) from None
    net.eval()
    try:
        meta = json.loads(ck.get("meta", "{}"))
        env_cfg = EnvConfig.from_dict(ck.get("env_config", {}))
    except (TypeError, ValueError, AttributeError) as exc:
        raise QuadgslError(f"checkpoint {path} is damaged: {_first_line(exc)}") from None
    return net, obs_cfg, env_cfg, meta


def load_training_checkpoint(path: Path) -> dict[str, Any]:
    """The dict of a training checkpoint (see the module docstring).

    A missing, empty, truncated or damaged file, one that is not a quadgsl training checkpoint,
    or weights holding NaN/inf raise QuadgslError."""
    if not path.exists():
        raise QuadgslError(f"--resume: no checkpoint at {path}")
    ck = _read(path, "--resume: checkpoint")
    missing = [k for k in TRAINING_KEYS if k not in ck]
    if missing:
        raise QuadgslError(
            f"--resume: {path} is not a training checkpoint (no {', '.join(missing)})"
        )
    for entry in ("model", "target"):
        if not isinstance(ck[entry], dict):
            raise QuadgslError(f"--resume: {path} is damaged: no {entry} entry")
        _check_finite(path, ck[entry], entry)
    return ck
