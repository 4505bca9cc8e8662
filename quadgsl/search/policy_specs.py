"""The ``--policy`` grammar and the :class:`Policy` protocol every window policy follows.

Specs (``run``, ``eval``, ``campaign`` and the body environment accept the same strings):

- ``dqn[:CKPT]``: a Dueling DQN checkpoint (a run folder means its ``policy.pt``; none means the
  shipped checkpoint),
- ``gradient | surge-cast | surge-spiral | infotaxis | random``: the classical baselines
  (:mod:`quadgsl.search.baselines`),
- ``dqn-blind[:CKPT]``: a checkpoint trained without the concentration and wind channels
  (``quadgsl train --blind``, ``ObsConfig.blind``); given a sighted checkpoint (the shipped one
  until a blind one ships) it falls back to ``dqn-zeroed``,
- ``dqn-zeroed[:CKPT]``: a sighted checkpoint with the concentration and wind channels of every
  observation zeroed (zeroed inputs, not a network trained without them),
- ``coverage``: the reference sweep of the known map that ignores gas and wind
  (:mod:`quadgsl.search.coverage`),
- ``onnx:PATH``: a model written by ``quadgsl export onnx`` (its observation settings and heading
  convention are read from the ONNX metadata, see :mod:`quadgsl.search.policy_models`),
- ``sb3:PATH``: a saved stable-baselines3 model (``.zip``) whose observation space is our
  ``(5, N, N)`` window and whose action space is ``Discrete(8)``,
- ``python:MODULE:CALLABLE``: ``MODULE`` a dotted module name (importable from ``sys.path``) or
  a ``.py`` file; ``CALLABLE`` either a function ``(obs, mask) -> int`` or a callable taking no
  arguments (e.g. a class) that returns a :class:`Policy` or such a function.

A window policy (everything but the baselines) sees, at each decision, ``obs``: the robot-centred
``(5, N, N)`` float32 window of :mod:`quadgsl.search.obs` and ``mask``: ``(8,)`` bool, the
headings it may pick (the free headings of the known map; all eight when none is free or when
evaluating with ``--unsafe``). Headings: 0 = east, counter-clockwise in 45° steps
(:data:`quadgsl.search.maps.HEADING_STEPS`). ``reset(info)`` starts an episode; ``info`` holds
``occupancy`` (``(ny, nx)`` bool, the known map), ``cell`` (m), ``rng`` (a numpy Generator) and
``obs_config`` (:class:`~quadgsl.search.obs.ObsConfig`). A hand-written policy may carry an
``obs_config`` attribute to choose its window (default ``ObsConfig()``).
"""

from __future__ import annotations

import copy
import importlib
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from quadgsl import QuadgslError
from quadgsl.search.baselines import BASELINES, GridBaseline
from quadgsl.search.coverage import Coverage
from quadgsl.search.obs import ObsConfig

#: spec kinds that take a ``:ARG`` (required for all but the DQN kinds).
ARG_KINDS = ("dqn", "onnx", "sb3", "python", "dqn-blind", "dqn-zeroed")
#: the kinds whose ``:ARG`` (a checkpoint) may be left out.
OPTIONAL_ARG_KINDS = ("dqn", "dqn-blind", "dqn-zeroed")
#: the policies fed the cell readings (not a window): the classical baselines and ``coverage``.
GRID_POLICIES: dict[str, type[GridBaseline]] = {**BASELINES, Coverage.name: Coverage}
#: every spec kind, in the order the help lists them.
POLICY_NAMES = ARG_KINDS + tuple(GRID_POLICIES)
#: the grammar as the CLI help and error messages show it (``random`` last).
POLICY_GRAMMAR = "dqn[:CKPT] | onnx:PATH | sb3:PATH | python:MODULE:CALLABLE | " + " | ".join(
    sorted(BASELINES, key=lambda name: name == "random")
)
#: the reference specs of the benchmark (accepted everywhere a ``--policy`` is).
REFERENCE_GRAMMAR = "dqn-blind[:CKPT] | dqn-zeroed[:CKPT] | coverage"
#: every accepted spec, as error messages show it.
FULL_GRAMMAR = f"{POLICY_GRAMMAR} | {REFERENCE_GRAMMAR}"


@runtime_checkable
class Policy(Protocol):
    """One robot's window policy: ``reset(info)`` per episode, ``act(obs (5, N, N) float32,
    mask (8,) bool) -> heading`` per decision (module docstring)."""

    def reset(self, info: Mapping[str, Any]) -> None: ...

    def act(self, obs: np.ndarray, mask: np.ndarray) -> int: ...


#: a stateless policy given as a function ``(obs, mask) -> heading``.
PolicyFunction = Callable[[np.ndarray, np.ndarray], int]


def parse_spec(spec: str) -> tuple[str, str | None]:
    """``"dqn:path.pt"`` → ``("dqn", "path.pt")``, ``"python:m:f"`` → ``("python", "m:f")``;
    an unknown kind or a missing/extra argument raises QuadgslError."""
    name, _, arg = spec.partition(":")
    name = name.strip().lower()
    if name not in POLICY_NAMES:
        raise QuadgslError(f"unknown policy {spec!r}; expected {FULL_GRAMMAR}")
    if arg and name not in ARG_KINDS:
        raise QuadgslError(f"policy {name} takes no argument (got {spec!r})")
    if not arg and name in ARG_KINDS and name not in OPTIONAL_ARG_KINDS:
        form = "python:MODULE:CALLABLE" if name == "python" else f"{name}:PATH"
        raise QuadgslError(f"policy {spec!r} needs an argument: {form}")
    return name, (arg or None)


def masked_argmax(scores: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The best-scoring allowed heading along the last axis (``scores``/``mask`` ``(..., 8)``);
    a row with no allowed heading takes the best of all eight."""
    ok = np.asarray(mask, dtype=bool)
    best: np.ndarray = np.where(ok | ~ok.any(axis=-1, keepdims=True), scores, -np.inf).argmax(
        axis=-1
    )
    return best


def policy_info(
    occupancy: np.ndarray, cell: float, rng: np.random.Generator, obs_config: ObsConfig
) -> dict[str, Any]:
    """The ``info`` a :class:`Policy` is reset with (module docstring)."""
    return {"occupancy": occupancy, "cell": float(cell), "rng": rng, "obs_config": obs_config}


def check_heading(value: Any, name: str) -> int:
    """``value`` as a heading 0..7; anything else raises QuadgslError naming the policy."""
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 8:
        raise QuadgslError(f"policy {name!r} returned {value!r}, expected a heading 0..7")
    return int(value)


class FunctionPolicy:
    """A :class:`Policy` around a stateless function ``(obs, mask) -> heading``."""

    def __init__(self, fn: PolicyFunction, obs_config: ObsConfig | None = None) -> None:
        self.fn = fn
        self.obs_config = obs_config or ObsConfig()

    def reset(self, info: Mapping[str, Any]) -> None:
        pass

    def act(self, obs: np.ndarray, mask: np.ndarray) -> int:
        return int(self.fn(obs, mask))


# ------------------------------------------------------------------- python:MODULE:CALLABLE
_PYTHON_FORM = (
    "python:MODULE:CALLABLE with CALLABLE a function (obs, mask) -> int or a callable taking no "
    "arguments that returns a Policy (reset(info), act(obs, mask) -> int) or such a function"
)


def _import_module(name: str, spec: str) -> Any:
    """A dotted module name, or a ``.py`` file (loaded under its stem)."""
    if name.endswith(".py") or "/" in name or "\\" in name:
        path = Path(name)
        if not path.is_file():
            raise QuadgslError(f"policy {spec!r}: module file {path} does not exist")
        mod_spec = importlib.util.spec_from_file_location(f"quadgsl_policy_{path.stem}", path)
        if mod_spec is None or mod_spec.loader is None:
            raise QuadgslError(f"policy {spec!r}: cannot load {path} as a Python module")
        module = importlib.util.module_from_spec(mod_spec)
        sys.modules[mod_spec.name] = module
        mod_spec.loader.exec_module(module)
        return module
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise QuadgslError(
            f"policy {spec!r}: cannot import module {name!r} ({exc}); expected {_PYTHON_FORM}"
        ) from exc


def _required_positional(obj: Any) -> int | None:
    """How many positional parameters ``obj`` requires (None: no readable signature)."""
    try:
        params = inspect.signature(obj).parameters.values()
    except (TypeError, ValueError):
        return None
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(p.kind in kinds and p.default is inspect.Parameter.empty for p in params)


def _as_policy(value: Any, spec: str) -> Policy:
    """A factory's result as a :class:`Policy` (a function becomes a :class:`FunctionPolicy`)."""
    if callable(getattr(value, "act", None)) and callable(getattr(value, "reset", None)):
        return value  # type: ignore[no-any-return]  # checked duck type
    if callable(value) and _required_positional(value) in (2, None):
        return FunctionPolicy(value)
    raise QuadgslError(
        f"policy {spec!r}: the callable returned {type(value).__name__}, expected a Policy "
        "(reset(info), act(obs, mask) -> int) or a function (obs, mask) -> int"
    )


def python_policy_factory(arg: str, spec: str) -> Callable[[], Policy]:
    """The factory of fresh :class:`Policy` objects a ``python:MODULE:CALLABLE`` spec names
    (called once here to check what it returns)."""
    module_name, sep, attr = arg.rpartition(":")
    if not sep or not module_name or not attr:
        raise QuadgslError(f"policy {spec!r}: expected {_PYTHON_FORM}")
    obj: Any = _import_module(module_name, spec)
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise QuadgslError(
                f"policy {spec!r}: module {module_name!r} has no attribute {attr!r}; "
                f"expected {_PYTHON_FORM}"
            )
        obj = getattr(obj, part)
    if not isinstance(obj, type) and callable(getattr(obj, "act", None)):
        instance = _as_policy(obj, spec)
        return lambda: copy.deepcopy(instance)
    n_required = _required_positional(obj) if callable(obj) else -1
    if isinstance(obj, type) or n_required == 0:
        if n_required != 0:
            raise QuadgslError(f"policy {spec!r}: {attr} must take no arguments")
        _as_policy(obj(), spec)
        return lambda: _as_policy(obj(), spec)
    if n_required == 2:
        shared = FunctionPolicy(obj)
        return lambda: shared
    raise QuadgslError(f"policy {spec!r}: {attr} is not usable; expected {_PYTHON_FORM}")


def policy_obs_config(policy: Any) -> ObsConfig:
    """A policy's ``obs_config`` attribute when it is an ObsConfig, else the defaults."""
    cfg = getattr(policy, "obs_config", None)
    return cfg if isinstance(cfg, ObsConfig) else ObsConfig()
