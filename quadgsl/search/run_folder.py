"""The training run folder (``runs/NAME``): what may be overwritten, what ``--resume`` must match,
and the range checks of the training settings, all made before any work starts.

A folder holding a run (``checkpoint.pt``, ``policy.pt`` or ``config.json``) is refused unless
the run is resumed or ``force`` is given. A resumed run must be asked for with the arguments stored
in its ``config.json``: a difference is an error naming every changed setting (the stored file is
never rewritten).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError
from quadgsl.io import atomic_write

#: Test hook: with ``QUADGSL_TEST_PAUSE_AT_STEP=N`` in the environment, a training run pauses for
#: good right after writing its checkpoint at step N (see :func:`pause_hook`).
PAUSE_ENV_VAR = "QUADGSL_TEST_PAUSE_AT_STEP"
#: The file :func:`pause_hook` creates in the run folder once paused.
PAUSED_MARKER = ".paused"

#: The files whose presence marks a folder as holding a training run.
RUN_FILES = ("checkpoint.pt", "policy.pt", "config.json")

#: Largest seed: numpy and torch both take any integer in [0, 2**63 - 1]; the training run also
#: seeds ``seed + 12345`` (the held-out evaluation), which must stay below 2**64.
MAX_SEED = 2**63 - 1
#: Most parallel environments of one run (each holds a full map state and observation window).
MAX_ENVS = 4096

#: The CLI flag of each stored setting, for error messages (``section.key`` → flag).
FLAGS: dict[str, str] = {
    "train.total_steps": "--steps",
    "train.seed": "--seed",
    "train.num_envs": "--envs",
    "train.buffer_size": "--buffer",
    "train.eval_every": "--eval-every",
    "train.eval_trials": "--eval-trials",
    "train.checkpoint_every": "--checkpoint-every",
    "train.learning_starts": "--learning-starts",
    "train.double_q": "--no-double-q",
    "train.conc_gain": "--conc-gain",
    "obs.coarse": "--coarse",
    "obs.blind": "--blind",
    "env.sensing": "--sensing",
    "train_maps": "--scenarios",
    "eval_maps": "--eval-scenarios",
}


def check_run_folder(out: str | os.PathLike[str], resume: bool, force: bool = False) -> None:
    """Refuse to start: a run in ``out`` without ``resume`` or ``force``; ``resume`` without a
    ``checkpoint.pt``; ``resume`` together with ``force``. QuadgslError naming the folder."""
    out = Path(out)
    if resume and force:
        raise QuadgslError("--resume and --force: give one (continue the run, or overwrite it)")
    if resume:
        if not (out / "checkpoint.pt").is_file():
            raise QuadgslError(f"--resume: no checkpoint at {out / 'checkpoint.pt'}")
        return
    present = [name for name in RUN_FILES if (out / name).exists()]
    if present and not force:
        raise QuadgslError(
            f"--out {out}: holds a training run ({', '.join(present)}); continue it with "
            "--resume, or overwrite it with --force"
        )


def pause_hook(steps: int, out: Path) -> None:
    """When ``steps`` equals :data:`PAUSE_ENV_VAR`: create ``out/.paused`` and sleep until killed.
    Lets a test kill a run (``kill -9``) at a known point, after that checkpoint is on disk."""
    limit = os.environ.get(PAUSE_ENV_VAR)
    if limit is None or steps != int(limit):
        return
    (out / PAUSED_MARKER).write_text(f"{os.getpid()}\n")
    while True:
        time.sleep(1.0)


def check_settings(cfg: Any, window: int, channels: int = 5) -> None:
    """Range checks of a ``DQNConfig`` ``cfg`` before anything is allocated (``window``: the
    observation window side, ``channels`` its channel count). QuadgslError naming the CLI flag
    and the value."""
    checks = (
        ("--steps", cfg.total_steps, 1, None),
        ("--envs", cfg.num_envs, 1, MAX_ENVS),
        ("--buffer", cfg.buffer_size, 1, None),
        ("--learning-starts", cfg.learning_starts, 0, None),
        ("--eval-every", cfg.eval_every, 0, None),
        ("--eval-trials", cfg.eval_trials, 1, None),
        ("--checkpoint-every", cfg.checkpoint_every, 1, None),
        ("--seed", cfg.seed, 0, MAX_SEED),
        ("batch_size", cfg.batch_size, 1, None),
        ("train_every", cfg.train_every, 1, None),
        ("target_every", cfg.target_every, 1, None),
    )
    for flag, value, lo, hi in checks:
        if isinstance(value, bool) or not isinstance(value, int):
            raise QuadgslError(f"{flag} must be an integer, got {value!r}")
        if value < lo or (hi is not None and value > hi):
            span = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise QuadgslError(f"{flag} must be {span}, got {value}")
    # float16 windows of `channels` channels per transition, plus its action, reward, done, mask
    per = channels * window * window * 2 + 8 + 4 + 1 + 8
    need = cfg.buffer_size * per
    have = _physical_memory()
    if have and need > have // 2:
        raise QuadgslError(
            f"--buffer {cfg.buffer_size}: the replay buffer needs {need / 2**30:.1f} GiB, more "
            f"than half of this machine's {have / 2**30:.1f} GiB"
        )


def _physical_memory() -> int:
    """Bytes of physical memory (0 when the system does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def _flat(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in d.items():
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def read_run_config(path: Path) -> dict[str, Any] | None:
    """The stored ``config.json`` of a run (None when absent); QuadgslError when unreadable."""
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise QuadgslError(f"--resume: {path} cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise QuadgslError(f"--resume: {path} is not a run configuration (a JSON object)")
    return data


def config_differences(stored: Mapping[str, Any], given: Mapping[str, Any]) -> list[str]:
    """``"--steps: 256 stored, 512 given"`` for every setting that differs (flattened keys; a
    key on one side only counts as a difference only when the other side has one)."""
    a, b = _flat(stored), _flat(given)
    diffs = []
    for key in sorted(set(a) & set(b)):
        if a[key] != b[key]:
            diffs.append(f"{FLAGS.get(key, key)}: {a[key]!r} stored, {b[key]!r} given")
    return diffs


def check_same_settings(source: Path, stored: Mapping[str, Any], given: Mapping[str, Any]) -> None:
    """QuadgslError listing every setting of ``given`` that differs from ``stored`` (read from
    ``source``)."""
    diffs = config_differences(stored, given)
    if diffs:
        raise QuadgslError(
            f"--resume: the arguments differ from those stored in {source}: " + "; ".join(diffs)
        )


def check_resume_config(out: Path, given: Mapping[str, Any]) -> bool:
    """Refuse a resume whose settings ``given`` (the ``config.json`` dict this run would write)
    differ from ``out/config.json``. Returns whether a stored configuration exists."""
    stored = read_run_config(out / "config.json")
    if stored is None:
        return False
    check_same_settings(out / "config.json", stored, given)
    return True


def run_config(
    cfg: Any,
    env_cfg: Any,
    obs_cfg: Any,
    net_cfg: Any,
    train_names: Sequence[str],
    eval_maps: Sequence[Any],
) -> dict[str, Any]:
    """What ``config.json`` holds: every setting of the run (the ``to_dict()`` of the DQN,
    environment, observation and network configurations, and the map names)."""
    return {
        "train": cfg.to_dict(),
        "env": env_cfg.to_dict(),
        "obs": obs_cfg.to_dict(),
        "net": net_cfg.to_dict(),
        "train_maps": list(train_names),
        "eval_maps": [m.name for m in eval_maps],
    }


def write_run_config(out: Path, config: Mapping[str, Any]) -> None:
    """``out/config.json`` (atomically)."""
    with atomic_write(out / "config.json", "w") as fh:
        fh.write(json.dumps(config, indent=1))
