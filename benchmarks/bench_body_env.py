"""Speed of the full-body environment quadgsl/GasSearchBody-v0 against real time and against
``run_mission`` on the same starts, measured in the same run.

Four figures, each a real-time factor (simulated seconds since launch / wall seconds; resets and
world builds included, the one-off JIT warm-up excluded), the shipped DQN deciding in all:

- ``run_mission``: ``quadgsl run``'s loop, one mission per start with ``--decisions`` decisions;
- ``env``: the same missions through ``GasSearchBodyEnv`` (``reset(seed)``, ``step`` until the end,
  the agent acting on the env's observation); same decisions, so the same simulated seconds;
- ``vector``: ``gymnasium.vector.AsyncVectorEnv`` over ``--procs`` processes, every sub-env on the
  same start and seed, ``--decisions`` vector steps (finished episodes auto-reset) per start;
- ``env_autoreset``: one ``GasSearchBodyEnv`` doing what one sub-env of ``vector`` does (the same
  start, seed and ``--decisions`` steps with the same auto-resets) per start.

``vector_over_env`` is ``vector / env_autoreset``: both run the same work per process, so the ratio
is the scaling over processes. The sub-envs are given identical work because ``AsyncVectorEnv``
steps in lockstep: with different starts one worker idles while the other walks a longer decision
(a diagonal or turning decision simulates up to twice the seconds of a straight one), which bounds
the speed-up below the number of processes whatever the env costs. ``env_autoreset`` and
``vector`` alternate over ``--rounds`` rounds (each round both, on every start), so both halves
of a round see the same machine load; the median round is reported with every round's ratio, and
``--ceiling S`` also measures ``bench_parallel_walk.py``'s two-walk scaling (walks of S simulated
seconds: the machine's two-process ceiling) in each round, its median (``ceiling_median``) and
``vector_over_ceiling`` = ``vector_over_env / ceiling_median``. ``--pin`` pins the vector's workers
one per CPU (``quadgsl.envs.body_vector``). ``vector_policy_share``: the part of the vector
run's wall time the parent spends in the policy. The policy's torch runs on one thread
in all figures, so its idle threads do not spin against the workers. The single-process figures
are also given per CPU second of the process (``*_cpu``: less sensitive to other processes on a
shared machine). The load average is printed with the figures.

    nice -n 5 python benchmarks/bench_body_env.py [--scenario lab] [--starts exp1 exp2]
        [--decisions 30] [--procs 2] [--seed 0] [--rounds 3] [--ceiling 60] [--pin] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from functools import partial
from typing import Any

import numpy as np


def _run_missions(
    scenario: str, starts: list[str], decisions: int, seed: int
) -> tuple[float, float]:
    from quadgsl.sim.mission import MissionConfig, prepare_mission, run_mission

    sim = wall = cpu = 0.0
    for start in starts:
        setup = prepare_mission(scenario, "dqn", start, MissionConfig(max_steps=decisions))
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_mission(setup, seed=seed)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += res.sim_seconds
    return sim / wall, sim / cpu


def _run_env(
    scenario: str, starts: list[str], decisions: int, seed: int, agent: Any
) -> tuple[float, float]:
    from quadgsl.envs.body import GasSearchBodyEnv

    sim = wall = cpu = 0.0
    for start in starts:
        env = GasSearchBodyEnv(
            scenario=scenario, start=start, max_steps=decisions, **agent.env_options()
        )
        t0, c0 = time.perf_counter(), time.process_time()
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(agent.act(obs, info["action_mask"]))
            done = terminated or truncated
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += info["sim_seconds"]
        env.close()
    return sim / wall, sim / cpu


def _single_round(env: Any, decisions: int, seed: int, agent: Any) -> tuple[float, float]:
    """Simulated and wall seconds of one env stepped as one sub-env of :func:`_vector_round`:
    ``decisions`` steps, the step after an episode's end resetting it (Gymnasium's next-step
    autoreset; ``reset()`` draws the next mission seed from the env's generator)."""
    sim = 0.0
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed)
    ended = False
    for _ in range(decisions):
        if ended:
            obs, info = env.reset()
            ended = False
            continue
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info["action_mask"]))
        ended = terminated or truncated
        if ended:
            sim += info["sim_seconds"]
    if not ended:
        sim += info["sim_seconds"]  # the episode still running
    return sim, time.perf_counter() - t0


def _vector_round(
    envs: Any, procs: int, decisions: int, seed: int, agent: Any
) -> tuple[float, float, float]:
    """Simulated, wall and policy seconds (the parent's share) of ``decisions`` vector steps of
    ``procs`` sub-envs on one start and seed."""
    sim = policy = 0.0
    seeds: list[int | None] = [seed] * procs
    t0 = time.perf_counter()
    obs, info = envs.reset(seed=seeds)
    for _ in range(decisions):
        masks = info["action_mask"]
        p0 = time.perf_counter()
        actions = np.array([agent.act(obs[i], masks[i]) for i in range(procs)])
        policy += time.perf_counter() - p0
        obs, _, terminated, truncated, info = envs.step(actions)
        ended = terminated | truncated
        sim += float(np.sum(info["sim_seconds"][ended]))
    sim += float(np.sum(info["sim_seconds"][~ended]))  # episodes still running
    return sim, time.perf_counter() - t0, policy


def _scaling(
    scenario: str,
    starts: list[str],
    decisions: int,
    procs: int,
    seed: int,
    agent: Any,
    rounds: int,
    ceiling_s: float = 0.0,
    pin: bool = False,
) -> dict[str, Any]:
    """``rounds`` interleaved rounds, each one env then ``procs`` sub-envs on every start (the
    same load for both halves of a round); per round the real-time factors and their ratio, and
    with ``ceiling_s`` > 0 the machine's two-process ceiling measured in the same round
    (``bench_parallel_walk.py``'s walks of ``ceiling_s`` simulated seconds)."""
    import gymnasium as gym

    from quadgsl.envs.body import GasSearchBodyEnv
    from quadgsl.envs.body_vector import body_vector_env

    singles, vectors = [], []
    pool = _ceiling_pool() if ceiling_s > 0 else None
    for start in starts:
        fn = partial(
            GasSearchBodyEnv,
            scenario=scenario,
            start=start,
            max_steps=decisions,
            **agent.env_options(),
        )
        envs = (
            body_vector_env(procs, pin_cpus=True, **fn.keywords)
            if pin
            else gym.vector.AsyncVectorEnv([fn] * procs)
        )
        env = fn()
        env.reset(seed=seed)
        envs.reset(seed=[seed] * procs)  # the sub-processes' JIT warm-up: not timed
        singles.append(env)
        vectors.append(envs)
    table = []
    try:
        for _ in range(rounds):
            one = np.zeros(2)
            many = np.zeros(3)
            for env, envs in zip(singles, vectors, strict=True):
                one += _single_round(env, decisions, seed, agent)
                many += _vector_round(envs, procs, decisions, seed, agent)
            table.append(
                {
                    "env_rtf": one[0] / one[1],
                    "vector_rtf": many[0] / many[1],
                    "ratio": (many[0] / many[1]) / (one[0] / one[1]),
                    "policy_share": many[2] / many[1],
                    "ceiling": _ceiling(pool, ceiling_s) if pool is not None else None,
                }
            )
    finally:
        for env, envs in zip(singles, vectors, strict=True):
            env.close()
            envs.close()
        if pool is not None:
            pool.close()
    ratios = [r["ratio"] for r in table]
    mid = table[int(np.argsort(ratios)[len(ratios) // 2])]  # the median round (upper for even)
    return {
        "env_autoreset_rtf": mid["env_rtf"],
        "vector_rtf": mid["vector_rtf"],
        "vector_over_env": mid["ratio"],
        "vector_over_env_max": max(ratios),
        "vector_over_env_rounds": [round(r, 3) for r in ratios],
        "vector_policy_share": mid["policy_share"],
        "ceiling_rounds": [round(r["ceiling"], 3) for r in table if r["ceiling"] is not None],
    }


def _over_ceiling(vector_over_env: float, ceiling_rounds: list[float]) -> dict[str, float]:
    """The ceiling's median round and the vector scaling as a fraction of it (``{}`` without
    ``--ceiling``): how much of what the host's two processes give at all the env reaches."""
    if not ceiling_rounds:
        return {}
    med = float(np.median(ceiling_rounds))
    return {"ceiling_median": round(med, 3), "vector_over_ceiling": round(vector_over_env / med, 3)}


def _ceiling_pool() -> Any:
    """Two warmed-up spawn workers for :func:`_ceiling`."""
    import multiprocessing as mp

    from bench_parallel_walk import walk

    pool = mp.get_context("spawn").Pool(2)
    pool.map(walk, [1.0, 1.0])
    walk(1.0)
    return pool


def _ceiling(pool: Any, seconds: float) -> float:
    """``bench_parallel_walk.py``'s scaling: 2 x one walk's wall time / two walks at once."""
    from bench_parallel_walk import walk

    one = walk(seconds)
    t0 = time.perf_counter()
    pool.map(walk, [seconds, seconds])
    return 2 * one / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="lab", help="scenario with a field (default lab)")
    ap.add_argument("--starts", nargs="+", default=["exp1", "exp2"], help="named starts or X,Y")
    ap.add_argument("--decisions", type=int, default=30, help="decision budget (default 30)")
    ap.add_argument("--procs", type=int, default=2, help="AsyncVectorEnv processes (default 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--rounds", type=int, default=3, help="interleaved one-env / vector rounds (default 3)"
    )
    ap.add_argument(
        "--ceiling",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="also measure the two-process ceiling in each round: bench_parallel_walk.py's "
        "walks of SECONDS simulated seconds (default 0: not measured)",
    )
    ap.add_argument(
        "--pin",
        action="store_true",
        help="vector workers pinned one per CPU (quadgsl.envs.body_vector.body_vector_env)",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)

    import torch

    from quadgsl.envs.body import GasSearchBodyEnv
    from quadgsl.envs.body_agent import BodyDQNAgent

    torch.set_num_threads(1)  # the policy's threads would spin against the env's workers
    agent = BodyDQNAgent.load("dqn")
    warm = GasSearchBodyEnv(scenario=args.scenario, start=args.starts[0], max_steps=1)
    warm.reset(seed=args.seed)  # JIT compilation and field loading: not timed
    warm.step(int(np.flatnonzero(warm.action_masks())[0]))
    warm.close()
    mission_rtf, mission_cpu = _run_missions(args.scenario, args.starts, args.decisions, args.seed)
    env_rtf, env_cpu = _run_env(args.scenario, args.starts, args.decisions, args.seed, agent)
    scaling = _scaling(
        args.scenario,
        args.starts,
        args.decisions,
        args.procs,
        args.seed,
        agent,
        args.rounds,
        args.ceiling,
        args.pin,
    )
    out = {
        "scenario": args.scenario,
        "starts": args.starts,
        "decisions": args.decisions,
        "procs": args.procs,
        "rounds": args.rounds,
        "pin": args.pin,
        "run_mission_rtf": round(mission_rtf, 2),
        "env_rtf": round(env_rtf, 2),
        "env_autoreset_rtf": round(scaling["env_autoreset_rtf"], 2),
        "vector_rtf": round(scaling["vector_rtf"], 2),
        "env_over_run_mission": round(env_rtf / mission_rtf, 3),
        "run_mission_rtf_cpu": round(mission_cpu, 2),
        "env_rtf_cpu": round(env_cpu, 2),
        "env_over_run_mission_cpu": round(env_cpu / mission_cpu, 3),
        "vector_over_env": round(scaling["vector_over_env"], 3),
        "vector_over_env_max": round(scaling["vector_over_env_max"], 3),
        "vector_over_env_rounds": scaling["vector_over_env_rounds"],
        "vector_policy_share": round(scaling["vector_policy_share"], 4),
        "ceiling_rounds": scaling["ceiling_rounds"],
        **_over_ceiling(scaling["vector_over_env"], scaling["ceiling_rounds"]),
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "cpu_count": os.cpu_count(),
    }
    for k, v in out.items():
        print(f"{k:>22}: {v}")
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
