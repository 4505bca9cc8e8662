"""Grid-environment throughput: batched env steps/s (with and without building the observation
windows) beside the Gymnasium single-env wrapper's steps/s, measured in the same run.

    python benchmarks/bench_gridenv.py --scenario empty15 --envs 1024 --steps 200
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="empty15", help="scenario name/path or synthetic:KIND")
    ap.add_argument("--envs", type=int, default=1024, help="batched environments")
    ap.add_argument("--steps", type=int, default=200, help="batched steps to time")
    ap.add_argument("--gym-steps", type=int, default=5000, help="single-env wrapper steps to time")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from quadgsl.search.env import GridEnv
    from quadgsl.search.gym_env import GasSearchEnv
    from quadgsl.search.maps import load_maps

    maps = load_maps(args.scenario)
    rng = np.random.default_rng(args.seed)
    env = GridEnv([maps], args.envs, np.random.default_rng(args.seed))
    env.reset()
    # random headings among the free ones, so that episodes run long (as a trained policy's do)
    def valid_random():
        ok = env.valid_actions()
        score = rng.random(ok.shape) + ok
        return score.argmax(axis=1)

    res = {"scenario": maps.name, "envs": args.envs}
    for observe in (False, True):
        acts = [valid_random() for _ in range(10)]
        t = time.perf_counter()
        for i in range(args.steps):
            env.step(acts[i % 10], observe=observe)
        dt = time.perf_counter() - t
        res["batched_steps_per_s_with_obs" if observe else "batched_steps_per_s_no_obs"] = args.envs * args.steps / dt
    genv = GasSearchEnv([maps])
    genv.reset(seed=args.seed)
    grng = np.random.default_rng(args.seed)
    t = time.perf_counter()
    for _ in range(args.gym_steps):
        _, _, term, trunc, _ = genv.step(int(grng.integers(0, 8)))
        if term or trunc:
            genv.reset()
    res["gym_steps_per_s"] = args.gym_steps / (time.perf_counter() - t)
    res["ratio_batched_with_obs_to_gym"] = res["batched_steps_per_s_with_obs"] / res["gym_steps_per_s"]
    print(json.dumps({k: (round(v, 1) if isinstance(v, float) else v) for k, v in res.items()}))


if __name__ == "__main__":
    main()
