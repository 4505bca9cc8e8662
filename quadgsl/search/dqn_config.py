"""The training hyper-parameters of the Dueling DQN (:func:`quadgsl.search.dqn.train`), one typed,
frozen dataclass with a reason per value; stored in every checkpoint and run folder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadgsl import QuadgslError
from quadgsl.io import DictRoundTrip


@dataclass(frozen=True)
class DQNConfig(DictRoundTrip):
    """Training hyperparameters."""

    #: total environment steps (transitions) of the run.
    total_steps: int = 2_000_000
    #: environments stepped together: 32 keeps acting cheap next to the 12 ms update.
    num_envs: int = 32
    #: replay capacity in transitions (float16 windows: ~10 kB each at N = 31).
    buffer_size: int = 50_000
    #: transitions collected with the random policy before the first update.
    learning_starts: int = 10_000
    #: one gradient update every this many iterations (an iteration = num_envs transitions).
    train_every: int = 1
    #: sampled transitions per update.
    batch_size: int = 64
    #: discount: a ~100-step horizon, the length of a typical search.
    gamma: float = 0.99
    #: Adam learning rate.
    learning_rate: float = 5e-4
    #: hard target-network copy every this many updates.
    target_every: int = 500
    #: double-Q targets (online argmax, target value) instead of the max of the target network.
    double_q: bool = True
    #: ε decays linearly from start to end over this fraction of the run.
    eps_start: float = 1.0
    eps_end: float = 0.05
    eps_fraction: float = 0.25
    #: gradient-norm clip: keeps early updates on the rare +1 rewards bounded.
    grad_clip: float = 10.0
    #: greedy evaluation on the held-out scenarios every this many steps (0: never).
    eval_every: int = 100_000
    #: evaluation trials per held-out scenario.
    eval_trials: int = 50
    #: checkpoint every this many steps.
    checkpoint_every: int = 100_000
    #: a ``train.csv`` row and TensorBoard scalars every this many steps (no effect on training).
    log_every: int = 1000
    #: act only among free headings (the known map), as the evaluation and deployment do: no
    #: training time is spent on collisions; bootstrap targets take the max over free headings.
    mask_invalid: bool = True
    #: torch threads (at most 2 are used): 1, as a second thread spin-waits on a loaded 2-core
    #: machine and slows the run down.
    threads: int = 1
    seed: int = 0
    #: per-episode concentration factor range ``(lo, hi)``, drawn log-uniformly at every
    #: training reset (a release-rate scale of the field; ``(1, 1)``: off). Evaluation never
    #: scales. ``(0.3, 3)`` spans a decade around the generated release rates.
    conc_gain: tuple[float, float] = (1.0, 1.0)
    #: κ of the potential-based shaping ``γΦ(s') − Φ(s)``, ``Φ = −κ · decisions to the goal``
    #: (:mod:`quadgsl.search.shaping`; training only, 0: off). 0.02 makes a move towards the
    #: source worth twice the step cost; success (+1) still dominates a whole search.
    shaping: float = 0.0
    #: per-episode factor range ``(lo, hi)`` on the robot sensors' noise draws (gas and wind),
    #: log-uniform at every training reset (``(1, 1)``: off; robot sensing only). Evaluation
    #: never scales.
    noise_gain: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.shaping) and 0.0 <= self.shaping <= 1.0):
            raise QuadgslError(f"--shaping must be in [0, 1], got {self.shaping}")
        for name, lo, hi in (("conc_gain", 0.01, 100.0), ("noise_gain", 0.1, 10.0)):
            given = getattr(self, name)
            pair = tuple(float(v) for v in given)
            if len(pair) != 2 or not lo <= pair[0] <= pair[1] <= hi:
                flag = "--" + name.replace("_", "-")
                raise QuadgslError(
                    f"{flag} must be LO HI with {lo:g} ≤ LO ≤ HI ≤ {hi:g}, got {given}"
                )
            object.__setattr__(self, name, pair)

    @property
    def randomizes_gain(self) -> bool:
        """Whether training draws a concentration factor per episode."""
        return self.conc_gain != (1.0, 1.0)

    @property
    def randomizes_noise(self) -> bool:
        """Whether training draws a sensor-noise factor per episode."""
        return self.noise_gain != (1.0, 1.0)
