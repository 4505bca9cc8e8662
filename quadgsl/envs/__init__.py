"""Gymnasium environments over the simulator; importing the package registers them.

``quadgsl/GasSearchGrid-v0`` (:class:`GasSearchGridEnv`, one grid search), its vector form
:class:`GridVectorEnv` (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``).
and ``quadgsl/GasSearchBody-v0`` (``quadgsl.envs.body.GasSearchBodyEnv``, the walking robot; it
imports MuJoCo, so only when made), over worker processes with :func:`body_vector_env`. See
``docs/gym.md`` and ``docs/body_env.md``.
"""

from __future__ import annotations

from quadgsl.envs.body_vector import body_vector_env
from quadgsl.envs.grid import GasSearchGridEnv
from quadgsl.envs.registration import BODY_ENV_ID, GRID_ENV_ID, register_envs
from quadgsl.envs.vector import GridVectorEnv
from quadgsl.search.gym_env import GasSearchEnv

register_envs()

__all__ = [
    "BODY_ENV_ID",
    "GRID_ENV_ID",
    "GasSearchEnv",
    "GasSearchGridEnv",
    "GridVectorEnv",
    "body_vector_env",
    "register_envs",
]
