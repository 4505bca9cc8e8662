"""The reinforcement-learning examples run end to end with tiny budgets (skipped without sb3)."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

torch = pytest.importorskip("torch")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TINY_ENV = ["--scenarios", "synthetic:boxes", "--window", "11", "--max-steps", "30"]


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"_example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def one_thread() -> Iterator[None]:
    n = torch.get_num_threads()
    torch.set_num_threads(1)  # a shared machine: no thread oversubscription
    yield
    torch.set_num_threads(n)


@pytest.mark.slow
@pytest.mark.parametrize("cnn", [False, True])
def test_maskable_ppo_example_learns_a_little(one_thread: None, cnn: bool) -> None:
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("sb3_contrib")
    mod = load("rl_maskable_ppo")
    argv = [*TINY_ENV, "--timesteps", "256", "--envs", "2", "--eval-episodes", "2"]
    out = mod.main(argv + (["--cnn"] if cnn else []))
    assert out["timesteps"] >= 256 and 0.0 <= out["success_rate"] <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize("sensing", ["ideal", "robot"])
def test_cleanrl_dqn_example_runs_on_the_vector_env(one_thread: None, sensing: str) -> None:
    mod = load("rl_cleanrl_dqn")
    out = mod.main(
        [
            *TINY_ENV,
            "--sensing",
            sensing,
            "--num-envs",
            "8",
            "--total-timesteps",
            "800",
            "--learning-starts",
            "200",
            "--batch-size",
            "16",
            "--buffer-size",
            "1000",
        ]
    )
    assert out["episodes"] > 0 and out["updates"] > 0
