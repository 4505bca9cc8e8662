"""A test hook that reaches a physics fault through the CLI: an impossible start state.

With ``QUADGSL_TEST_INITIAL_VELOCITY="VX,VY,VZ"`` (m/s, world frame) in the environment, every
:class:`~quadgsl.sim.walk.Walker` run (``quadgsl walk``, each mission of ``run``, ``campaign``
and the body environment) starts the trunk at that linear velocity. A velocity beyond what the
robot can reach makes the physics diverge (or MuJoCo reset its state by itself); the run must end
in one clear error, never in a silent restart or a written result
(``tests/sim/test_physics_fault_cli.py``, ``benchmarks/bad_inputs.py``). Unset: no effect.
"""

from __future__ import annotations

import os

from quadgsl import QuadgslError
from quadgsl.robot.world import World

#: The environment variable of the hook (module docstring).
INITIAL_VELOCITY_ENV = "QUADGSL_TEST_INITIAL_VELOCITY"


def apply_initial_velocity(world: World) -> None:
    """Set the trunk's linear velocity from :data:`INITIAL_VELOCITY_ENV` when it is set."""
    text = os.environ.get(INITIAL_VELOCITY_ENV)
    if not text:
        return
    try:
        velocity = [float(v) for v in text.split(",")]
    except ValueError:
        velocity = []
    if len(velocity) != 3:
        raise QuadgslError(f"{INITIAL_VELOCITY_ENV} must be VX,VY,VZ in m/s, got {text!r}")
    a = world.root_qvel_adr
    world.data.qvel[a : a + 3] = velocity


#: Trunk speed (m/s) no walking or falling robot reaches (a 1 m fall ends at 4.4 m/s; the gait's
#: command is below 1 m/s): a faster trunk is a diverged simulation, not a result.
MAX_TRUNK_SPEED = 20.0


def trunk_speed_fault(world: World) -> str:
    """A description of the fault when the trunk moves faster than :data:`MAX_TRUNK_SPEED`,
    else ``""``."""
    a = world.root_qvel_adr
    vx, vy, vz = world.data.qvel[a : a + 3].tolist()
    speed = (vx * vx + vy * vy + vz * vz) ** 0.5
    if not speed > MAX_TRUNK_SPEED:  # NaN: reported by the caller's finiteness check
        return ""
    return f"the trunk moves at {speed:.3g} m/s, above the physical limit {MAX_TRUNK_SPEED} m/s"
