"""The body environment over pinned worker processes (quadgsl.envs.body_vector)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.envs.body_vector import body_vector_env, worker_cpus
from quadgsl.search.synthetic import SyntheticField

from .test_body_env import TINY


def test_worker_cpus_cycle_over_the_allowed_cpus() -> None:
    cpus = sorted(os.sched_getaffinity(0))
    got = worker_cpus(2 * len(cpus) + 1)
    assert got == [cpus[i % len(cpus)] for i in range(2 * len(cpus) + 1)]


@pytest.mark.slow
def test_pinned_workers_step_and_match_unpinned_workers() -> None:
    opts = {"scenario": TINY, "field": SyntheticField(TINY), "start": "a", "max_steps": 2}
    runs = []
    mine = os.sched_getaffinity(0)
    for pin in (True, False):
        envs = body_vector_env(2, pin_cpus=pin, **opts)
        try:
            obs, info = envs.reset(seed=[0, 1])
            rows = [obs.copy()]
            for a in ([4, 4], [0, 0]):
                obs, reward, _, truncated, info = envs.step(np.array(a))
                rows.append(obs.copy())
            assert truncated.all() and (info["sim_seconds"] > 4.0).all()
            affinity = [os.sched_getaffinity(p.pid) for p in envs.processes]
            assert os.sched_getaffinity(0) == mine  # the parent is never pinned
            if pin:
                assert affinity == [{c} for c in worker_cpus(2)]
            else:
                assert affinity == [mine] * 2
            runs.append((rows, reward.copy()))
        finally:
            envs.close()
    # pinning moves processes, not results
    (a_rows, a_rew), (b_rows, b_rew) = runs
    assert all(np.array_equal(x, y) for x, y in zip(a_rows, b_rows, strict=True))
    assert np.array_equal(a_rew, b_rew)


def test_unknown_option_is_refused_before_any_worker_starts() -> None:
    with pytest.raises(QuadgslError, match=r"unknown option.*scenarioo"):
        body_vector_env(2, scenarioo="lab")
    with pytest.raises(QuadgslError, match="num_envs: must be >= 1"):
        body_vector_env(0)
