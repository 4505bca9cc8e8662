"""The end-to-end gas-source search: a navigation policy drives the full-body walking robot.

One mission = one episode of the grid environment played by the MuJoCo robot:

1. The robot stands at the start cell's waypoint on the scenario's rugged map (heightfield bumps,
   obstacle blocks and meshes). The navigation grid fits the robot's footprint radius
   (:attr:`quadgsl.robot.params.RobotParams.footprint_radius`; :mod:`quadgsl.terrain.navgrid`,
   ``MissionConfig.nav_grid``) and is known.
2. At each decision the policy reads the reading recorded at the robot's cell
   (:class:`CellObservation`; a DQN policy builds its window observation from these with the
   deployment :class:`~quadgsl.search.deploy.ObservationBuilder`) and picks one of 8 headings
   (:data:`quadgsl.search.maps.HEADING_STEPS`: 0 = east, counter-clockwise in 45° steps).
3. The robot walks to the waypoint of the neighbouring cell in that heading under the three-layer
   controller. It is omnidirectional: the body is not turned; a body-frame velocity command points
   at the target centre from the *current* trunk position (so drift is corrected continuously) and a
   small yaw-rate feedback holds the start yaw
   (:func:`~quadgsl.sim.mission_cells.velocity_command`).
4. While it walks, the gas sensor and the anemometer are sampled from the field at the world pose of
   the sensor sites at their own rates with their own noise and dynamics; the reading recorded for
   a cell is the mean of the samples near its centre on the final approach
   (:mod:`quadgsl.sim.mission_sensing`).
5. **Field time** = ``MissionConfig.launch_offset_s`` (30 s: the paper launches the robot after
   30 s of dispersion) + simulated seconds since launch, replayed over the field's stationary part
   past its end (:func:`~quadgsl.sim.mission_sensing.field_time`).
6. The episode ends as in the grid environment: success when the robot's cell is the source cell or
   one of its 8 neighbours; failure on a move into an obstacle / off the map (the move is not
   executed — the grid is known, the environment counts it as a collision) or after ``max_steps``
   decisions; also when the robot falls (trunk tilt or height out of bounds), when it cannot reach a
   cell within ``cell_timeout_s`` (stuck) or at ``time_limit_s``.

:class:`Mission` is the episode as an object with task hooks (``reset``, ``step(heading)``,
``result``) so that an outside policy can pick each heading; :func:`run_mission` plays a whole
mission with the set-up's own policy. The set-up, sensing, cell helpers and result live in
``mission_setup``, ``mission_sensing``, ``mission_cells`` and ``mission_result``; their public
names are importable from here too.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tqdm import tqdm

from quadgsl.control.config import ControllerConfig
from quadgsl.sim.mission_cells import (
    cell_centre,
    cell_of,
    grid_step_length,
    is_success_cell,
    path_length,
    velocity_command,
)
from quadgsl.sim.mission_config import MissionConfig
from quadgsl.sim.mission_result import MissionResult
from quadgsl.sim.mission_sensing import (
    FoldedField,
    field_time,
    gas_reading,
    make_sensors,
    wind_reading,
)
from quadgsl.sim.mission_setup import (
    DEFAULT_BLOCK_HEIGHT,
    HeadingPolicy,
    MissionField,
    MissionScenario,
    MissionSetup,
    check_start_cell,
    grid_maps,
    load_navigation,
    load_scenario_and_field,
    make_mission_policy,
    parse_start,
    policy_act,
    prepare_mission,
    reset_policy,
    terrain_for_scenario,
)
from quadgsl.sim.mission_task import (
    TERMINAL_REASONS,
    TRUNCATION_REASONS,
    CellObservation,
    Mission,
)

__all__ = [
    "DEFAULT_BLOCK_HEIGHT",
    "TERMINAL_REASONS",
    "TRUNCATION_REASONS",
    "CellObservation",
    "FoldedField",
    "HeadingPolicy",
    "Mission",
    "MissionConfig",
    "MissionField",
    "MissionResult",
    "MissionScenario",
    "MissionSetup",
    "cell_centre",
    "cell_of",
    "check_start_cell",
    "field_time",
    "gas_reading",
    "grid_maps",
    "grid_step_length",
    "is_success_cell",
    "load_navigation",
    "load_scenario_and_field",
    "make_mission_policy",
    "make_sensors",
    "parse_start",
    "path_length",
    "policy_act",
    "prepare_mission",
    "reset_policy",
    "run_mission",
    "terrain_for_scenario",
    "velocity_command",
    "wind_reading",
]


def run_mission(
    setup: MissionSetup,
    seed: int = 0,
    video: str | Path | None = None,
    progress: bool = False,
    controller_config: ControllerConfig | None = None,
) -> MissionResult:
    """Play one mission with ``setup.policy`` (module docstring) and return its
    :class:`MissionResult`.

    ``seed`` drives the sensor noise and any policy randomness (same seed → same result);
    ``video``: an MP4 path (plume filaments, source marker, trunk trail drawn into the scene);
    ``progress``: a tqdm bar over decisions on stderr."""
    mission = Mission(setup, setup.policy, video=video, controller_config=controller_config)
    bar = None
    finished = False  # a failed or interrupted mission writes no video
    try:
        mission.reset(seed)
        if progress:
            bar = tqdm(
                total=setup.cfg.max_steps,
                desc=f"{setup.scenario.name}/{setup.start_name}",
                unit="cell",
                file=sys.stderr,
                dynamic_ncols=True,
                leave=False,
            )
        while not mission.done:
            mission.step(mission.policy_heading())
            if bar is not None:
                bar.update(1)
        finished = True
    finally:
        if bar is not None:
            bar.close()
        mission.close(write_video=finished)
    return mission.result()
