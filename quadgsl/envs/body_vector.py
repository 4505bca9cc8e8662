"""The full-body environment over worker processes: ``gymnasium.vector.AsyncVectorEnv`` of
:class:`quadgsl.envs.body.GasSearchBodyEnv`, optionally one CPU per worker.

``body_vector_env(num_envs, pin_cpus=False, **options)`` is
``AsyncVectorEnv([partial(GasSearchBodyEnv, **options)] * num_envs)``; with ``pin_cpus=True``
worker ``i`` first restricts itself to CPU ``cpus[i % len(cpus)]`` of the parent's allowed CPUs
(``os.sched_setaffinity``), so the scheduler does not move the workers between cores (each keeps
its caches). The parent process is left alone (``AsyncVectorEnv`` builds one env in the parent
for its spaces: that one is not pinned). Pinning helps on an otherwise idle machine; on a
machine shared with other CPU-bound work a pinned worker cannot move to a freer core. Where the
system has no ``sched_setaffinity`` (not Linux), ``pin_cpus=True`` is an error.
"""

from __future__ import annotations

import os
from functools import partial
from typing import Any

import gymnasium as gym

from quadgsl import QuadgslError


def _make_env(cpu: int | None, parent: int, options: dict[str, Any]) -> gym.Env[Any, Any]:
    """A body env, its worker restricted to ``cpu`` (None: not pinned). ``AsyncVectorEnv`` also
    calls the first factory in the parent (pid ``parent``) for the spaces: never pinned."""
    from quadgsl.envs.body import GasSearchBodyEnv

    if cpu is not None and os.getpid() != parent:
        os.sched_setaffinity(0, {cpu})
    return GasSearchBodyEnv(**options)


def worker_cpus(num_envs: int) -> list[int]:
    """The CPU of each of ``num_envs`` pinned workers: the parent's allowed CPUs in turn."""
    if not hasattr(os, "sched_getaffinity"):
        raise QuadgslError("pin_cpus: this system has no sched_setaffinity (Linux only)")
    cpus = sorted(os.sched_getaffinity(0))
    return [cpus[i % len(cpus)] for i in range(num_envs)]


def body_vector_env(
    num_envs: int = 2, pin_cpus: bool = False, **options: Any
) -> gym.vector.AsyncVectorEnv:
    """``num_envs`` body environments with ``options`` (``GasSearchBodyEnv``'s) in as many
    worker processes; ``pin_cpus``: one CPU per worker (module docstring)."""
    from quadgsl.envs.body import ENV_ID, OPTIONS

    if int(num_envs) < 1:
        raise QuadgslError(f"num_envs: must be >= 1, got {num_envs}")
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:  # refused here, not as a worker's traceback
        raise QuadgslError(
            f"{ENV_ID}: unknown option(s) {', '.join(unknown)}; expected any of "
            f"{', '.join(OPTIONS)}"
        )
    n = int(num_envs)
    cpus: list[int | None] = list(worker_cpus(n)) if pin_cpus else [None] * n
    me = os.getpid()
    return gym.vector.AsyncVectorEnv([partial(_make_env, c, me, dict(options)) for c in cpus])


__all__ = ["body_vector_env", "worker_cpus"]
