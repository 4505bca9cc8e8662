"""Gymnasium-interface throughput, one run: the vector env (``GridVectorEnv``) with float16 and
float32 windows, the raw batched ``GridEnv.step`` with windows (the same-run reference), and the
single environment (``GasSearchGridEnv`` directly, through ``gym.make``'s wrappers, and the B = 1
batched env stepped the way a batch-machinery wrapper would), with the 1-min load average; the
vector env and the raw batch with ``sensing="robot"`` too (float16 and float32), and the single
env with it (float32; it steps the B = 1 batch).

    nice -n 5 python benchmarks/bench_gym.py --scenario empty15 --envs 1024 --steps 200

Actions cycle over 10 precomputed arrays of free headings (long episodes, as a trained policy's
are). The batched modes are interleaved over ``--repeats`` rounds and each mode's best round is
reported (the machine is shared); the ratios to the raw ``GridEnv.step`` are load-robust.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from bench_args import print_rounded_json

import quadgsl.envs
from quadgsl.search.env import GridEnv
from quadgsl.search.maps import GridMaps, load_maps
from quadgsl.search.obs import ObsConfig


def free_actions(mask: np.ndarray, rng: np.random.Generator, k: int = 10) -> list[np.ndarray]:
    """``k`` arrays of random free headings for the masks ``(B, 8)``."""
    return [np.argmax(rng.random(mask.shape) + mask, axis=-1) for _ in range(k)]


def time_batched(step: Callable[[np.ndarray], object], acts: list[np.ndarray], n: int) -> float:
    """Environment steps per second of ``n`` calls of ``step`` (``len(acts[0])`` envs each)."""
    t = time.perf_counter()
    for i in range(n):
        step(acts[i % len(acts)])
    return len(acts[0]) * n / (time.perf_counter() - t)


def time_single(env: gym.Env, n: int, seed: int) -> float:
    """Steps per second of one environment over ``n`` steps of random free headings (a cycle
    of precomputed headings, each replaced by the next free one: the policy costs little)."""
    heads = np.random.default_rng(seed).integers(0, 8, 4096).tolist()
    _, info = env.reset(seed=seed)
    mask = info["action_mask"].tolist()
    t = time.perf_counter()
    for i in range(n):
        a = heads[i % 4096]
        while not mask[a]:
            a = (a + 1) % 8
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            _, info = env.reset()
        mask = info["action_mask"].tolist()
    return n / (time.perf_counter() - t)


def time_single_batched(maps: GridMaps, n: int, seed: int) -> float:
    """Steps per second of a B = 1 ``GridEnv`` (step, window copy, mask) with free headings."""
    env = GridEnv([maps], 1, np.random.default_rng(seed), autoreset=True)
    env.reset()
    rng = np.random.default_rng(seed)
    t = time.perf_counter()
    for _ in range(n):
        a = np.argmax(rng.random((1, 8)) + env.valid_actions(), axis=1)
        obs, *_ = env.step(a)
        assert obs is not None
        obs[0].copy()
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="empty15", help="scenario name/path or synthetic:KIND")
    ap.add_argument("--envs", type=int, default=1024, help="vectorised environments")
    ap.add_argument("--steps", type=int, default=200, help="batched steps per mode and round")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds (best reported)")
    ap.add_argument("--single-steps", type=int, default=20000, help="single-env steps to time")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    maps = load_maps(args.scenario)
    rng = np.random.default_rng(args.seed)
    modes: dict[str, tuple[Callable[[np.ndarray], object], list[np.ndarray]]] = {}
    for dt in ("float16", "float32"):
        vec = quadgsl.envs.GridVectorEnv(args.envs, scenarios=[maps], obs_dtype=dt)
        _, info = vec.reset(seed=args.seed)
        modes[f"vector_{dt}"] = (vec.step, free_actions(info["action_mask"], rng))
        raw = GridEnv(
            [maps], args.envs, np.random.default_rng(args.seed), obs_config=ObsConfig(dtype=dt)
        )
        raw.reset()
        modes[f"gridenv_{dt}"] = (raw.step, free_actions(raw.valid_actions(), rng))
    # robot sensing (maps at the e-nose height, the sensors): the vector env and its raw batch
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.sensing import enose_height

    maps_z = load_maps(args.scenario, z=enose_height())
    for dt in ("float16", "float32"):
        vec = quadgsl.envs.GridVectorEnv(
            args.envs, scenarios=[maps_z], sensing="robot", obs_dtype=dt
        )
        _, info = vec.reset(seed=args.seed)
        modes[f"vector_{dt}_robot"] = (vec.step, free_actions(info["action_mask"], rng))
        raw = GridEnv(
            [maps_z],
            args.envs,
            np.random.default_rng(args.seed),
            EnvConfig(sensing="robot"),
            ObsConfig(dtype=dt),
        )
        raw.reset()
        modes[f"gridenv_{dt}_robot"] = (raw.step, free_actions(raw.valid_actions(), rng))
    best = dict.fromkeys(modes, 0.0)
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        for key, (step, acts) in modes.items():
            best[key] = max(best[key], time_batched(step, acts, args.steps))
    res: dict[str, object] = {"scenario": maps.name, "envs": args.envs, "steps": args.steps}
    res.update({f"{k}_steps_per_s": v for k, v in best.items()})
    for dt in ("float16", "float32", "float16_robot", "float32_robot"):
        res[f"ratio_vector_to_gridenv_{dt}"] = best[f"vector_{dt}"] / best[f"gridenv_{dt}"]
    n = args.single_steps
    single = {
        "single_float32": quadgsl.envs.GasSearchGridEnv([maps], obs_dtype="float32"),
        "single_float16": quadgsl.envs.GasSearchGridEnv([maps], obs_dtype="float16"),
        "single_gym_make_float32": gym.make(quadgsl.envs.GRID_ENV_ID, scenarios=[maps]),
        "single_float32_robot": quadgsl.envs.GasSearchGridEnv([maps_z], sensing="robot"),
    }
    sbest = {
        k: max(time_single(e, n, args.seed) for _ in range(args.repeats)) for k, e in single.items()
    }
    sbest["single_batched_b1_float16"] = max(
        time_single_batched(maps, n // 4, args.seed) for _ in range(args.repeats)
    )
    res.update({f"{k}_steps_per_s": v for k, v in sbest.items()})
    res["ratio_single_float16_to_batched_b1"] = (
        sbest["single_float16"] / sbest["single_batched_b1_float16"]
    )
    res["ratio_gridenv_float16_to_single_float32"] = (
        best["gridenv_float16"] / sbest["single_float32"]
    )
    res["load_1min_start"], res["load_1min_end"] = load0, os.getloadavg()[0]
    print_rounded_json(res)


if __name__ == "__main__":
    main()
