"""Grid-environment throughput: batched env steps/s state-only (no observation windows), with the
windows in the default dtype (float16) and, as a same-run reference, with float32 windows, with
``robot`` sensing (the robot's sensor models, maps at e-nose height) beside ``ideal``, and the
Gymnasium single-env wrapper's steps/s, all measured in the same run (with the 1-min load).

    python benchmarks/bench_gridenv.py --scenario empty15 --envs 1024 --steps 200

The five batched modes are interleaved over ``--repeats`` rounds and the best round of each is
reported (the machine is shared, so the best round is the least disturbed one); the ratios
with-windows / state-only and robot / ideal are load-robust.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from bench_args import print_rounded_json


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="empty15", help="scenario name/path or synthetic:KIND")
    ap.add_argument("--envs", type=int, default=1024, help="batched environments")
    ap.add_argument(
        "--steps", type=int, default=200, help="batched steps to time per mode and round"
    )
    ap.add_argument(
        "--repeats", type=int, default=3, help="interleaved rounds (best round reported)"
    )
    ap.add_argument("--gym-steps", type=int, default=5000, help="single-env wrapper steps to time")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from quadgsl.search.env import EnvConfig, GridEnv
    from quadgsl.search.gym_env import GasSearchEnv
    from quadgsl.search.maps import load_maps
    from quadgsl.search.obs import ObsConfig
    from quadgsl.search.sensing import sensing_height

    maps = load_maps(args.scenario)
    rng = np.random.default_rng(args.seed)
    at_nose = load_maps(args.scenario, z=sensing_height("robot"))
    envs = {
        (dt, sensing): GridEnv(
            [at_nose if sensing == "robot" else maps],
            args.envs,
            np.random.default_rng(args.seed),
            EnvConfig(sensing=sensing),
            obs_config=ObsConfig(dtype=dt),
        )
        for dt, sensing in (("float16", "ideal"), ("float32", "ideal"), ("float16", "robot"))
    }
    for env in envs.values():
        env.reset()

    # random headings among the free ones, so that episodes run long (as a trained policy's do)
    def valid_random(env):
        ok = env.valid_actions()
        score = rng.random(ok.shape) + ok
        return score.argmax(axis=1)

    modes = {
        "batched_steps_per_s_no_obs": ("float16", "ideal", False),
        "batched_steps_per_s_with_obs": ("float16", "ideal", True),
        "batched_steps_per_s_with_obs_float32": ("float32", "ideal", True),
        "batched_steps_per_s_robot_no_obs": ("float16", "robot", False),
        "batched_steps_per_s_robot_with_obs": ("float16", "robot", True),
    }
    best = dict.fromkeys(modes, 0.0)
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        for key, (dt, sensing, observe) in modes.items():
            env = envs[dt, sensing]
            acts = [valid_random(env) for _ in range(10)]
            t = time.perf_counter()
            for i in range(args.steps):
                env.step(acts[i % 10], observe=observe)
            best[key] = max(best[key], args.envs * args.steps / (time.perf_counter() - t))
    res = {
        "scenario": maps.name,
        "envs": args.envs,
        "steps": args.steps,
        "repeats": args.repeats,
        "obs_dtype": ObsConfig().dtype,
        **best,
    }
    genv = GasSearchEnv([maps])
    genv.reset(seed=args.seed)
    grng = np.random.default_rng(args.seed)
    t = time.perf_counter()
    for _ in range(args.gym_steps):
        _, _, term, trunc, _ = genv.step(int(grng.integers(0, 8)))
        if term or trunc:
            genv.reset()
    res["gym_steps_per_s"] = args.gym_steps / (time.perf_counter() - t)
    res["ratio_with_obs_to_no_obs"] = (
        res["batched_steps_per_s_with_obs"] / res["batched_steps_per_s_no_obs"]
    )
    res["ratio_with_obs_float32_to_no_obs"] = (
        res["batched_steps_per_s_with_obs_float32"] / res["batched_steps_per_s_no_obs"]
    )
    res["ratio_robot_to_ideal_with_obs"] = (
        res["batched_steps_per_s_robot_with_obs"] / res["batched_steps_per_s_with_obs"]
    )
    res["ratio_robot_to_ideal_no_obs"] = (
        res["batched_steps_per_s_robot_no_obs"] / res["batched_steps_per_s_no_obs"]
    )
    res["ratio_batched_with_obs_to_gym"] = (
        res["batched_steps_per_s_with_obs"] / res["gym_steps_per_s"]
    )
    res["load_1min_start"], res["load_1min_end"] = load0, os.getloadavg()[0]
    print_rounded_json(res)


if __name__ == "__main__":
    main()
