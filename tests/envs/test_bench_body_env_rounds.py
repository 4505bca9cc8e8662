"""``benchmarks/bench_body_env.py`` interleaves one-env and vector rounds and measures the
two-process ceiling in the same rounds."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_rounds_and_ceiling_are_reported_per_round(tmp_path: Path) -> None:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    argv = ["--starts", "exp1", "--decisions", "1", "--rounds", "2", "--ceiling", "0.5", "--json"]
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_body_env.py"), *argv],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["rounds"] == 2 and len(res["vector_over_env_rounds"]) == 2
    assert len(res["ceiling_rounds"]) == 2 and all(r > 0 for r in res["ceiling_rounds"])
    assert res["vector_over_env"] in res["vector_over_env_rounds"]
    med = sorted(res["ceiling_rounds"])
    assert res["ceiling_median"] == pytest.approx((med[0] + med[1]) / 2, abs=1e-3)
    assert res["vector_over_ceiling"] == pytest.approx(
        res["vector_over_env"] / res["ceiling_median"], abs=2e-3
    )
    assert 0 <= res["vector_policy_share"] < 1
