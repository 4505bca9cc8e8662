"""ONNX export of a DQN policy: input ``obs`` ``(B, C, N, N)`` float32 (C =
``ObsConfig.n_channels``, 5 by default) → output ``q`` ``(B, 8)``
(dynamic batch), with the observation settings, channels and heading convention as metadata
(:func:`quadgsl.search.policy_models.onnx_metadata`; the action mask is applied outside the graph).
The export is checked against torch with onnxruntime on random observations."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import onnx
import torch

from quadgsl import QuadgslError
from quadgsl.io import atomic_path
from quadgsl.search.checkpoint import load_policy_checkpoint
from quadgsl.search.network import DuelingQNet
from quadgsl.search.policies import resolve_checkpoint
from quadgsl.search.policy_models import onnx_metadata


def export_onnx(
    checkpoint: str | None, out: str | Path, seed: int = 0, check_batch: int = 64
) -> dict[str, Any]:
    """Write ``out`` and return ``{"out", "checkpoint", "window", "max_abs_diff",
    "same_actions", "exporter"}``."""
    path = resolve_checkpoint(checkpoint)
    net, obs_cfg, env_cfg, _ = load_policy_checkpoint(path)
    n = obs_cfg.window
    dummy = torch.zeros(1, obs_cfg.n_channels, n, n)
    out = Path(out)
    exporter = "dynamo"
    with atomic_path(out, suffix=".onnx") as tmp:
        try:
            prog = torch.onnx.export(
                net,
                (dummy,),
                input_names=["obs"],
                output_names=["q"],
                dynamic_shapes={"obs": {0: torch.export.Dim("batch", min=1, max=4096)}},
                dynamo=True,
                external_data=False,
            )
            if prog is None:
                raise RuntimeError("the dynamo exporter returned no program")
            prog.save(str(tmp))
        except Exception:  # fall back to the TorchScript exporter
            exporter = "torchscript"
            torch.onnx.export(
                net,
                (dummy,),
                str(tmp),
                input_names=["obs"],
                output_names=["q"],
                dynamic_axes={"obs": {0: "batch"}, "q": {0: "batch"}},
                dynamo=False,
            )
        _write_metadata(tmp, onnx_metadata(obs_cfg, env_cfg))
    diff, same = check_onnx(net, out, n, seed, check_batch, obs_cfg.n_channels)
    if diff > 1e-5 or not same:
        raise QuadgslError(f"ONNX export {out} disagrees with torch (max abs diff {diff:.2e})")
    return {
        "out": str(out),
        "checkpoint": str(path),
        "window": n,
        "max_abs_diff": diff,
        "same_actions": same,
        "exporter": exporter,
    }


def _write_metadata(path: Path, meta: dict[str, str]) -> None:
    """Set ``meta`` as the model's ``metadata_props`` (replacing keys of the same name)."""
    model = onnx.load(str(path))
    keep = [p for p in model.metadata_props if p.key not in meta]
    del model.metadata_props[:]
    model.metadata_props.extend(keep)
    for key, value in meta.items():
        model.metadata_props.add(key=key, value=value)
    onnx.save(model, str(path))


def check_onnx(
    net: DuelingQNet,
    onnx_path: str | Path,
    window: int,
    seed: int = 0,
    batch: int = 64,
    channels: int = 5,
) -> tuple[float, bool]:
    """Max |onnxruntime − torch| over random ``(batch, channels, window, window)`` observations,
    and whether the argmax actions agree."""
    import onnxruntime as ort  # optional dependency, needed only to check an export

    rng = np.random.default_rng(seed)
    obs = rng.random((batch, channels, window, window), dtype=np.float32)
    obs[:, 1] = obs[:, 1] > 0.8  # obstacle channel is binary
    if channels >= 5:
        obs[:, 3:5] = obs[:, 3:5] * 2 - 1  # wind channels are signed
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    q_onnx = sess.run(["q"], {"obs": obs})[0]
    with torch.no_grad():
        q_torch = net(torch.from_numpy(obs)).numpy()
    return float(np.abs(q_onnx - q_torch).max()), bool(
        (q_onnx.argmax(1) == q_torch.argmax(1)).all()
    )
