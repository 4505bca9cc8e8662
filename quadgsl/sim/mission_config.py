"""The parameters of an end-to-end mission (:class:`MissionConfig`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadgsl.sim.localization import check_pose_noise, check_state


@dataclass(frozen=True)
class MissionConfig:
    """Parameters of a mission (defaults reproduce the paper's set-up); SI units."""

    #: Navigation cell (m): the paper grids its arenas into 0.5 m cells; the DQN was trained on it.
    cell: float = 0.5
    #: Navigation grid of the robot: ``"clearance"`` — a cell is free where the robot's footprint
    #: fits somewhere in it (exact clearance on a 2.5 cm raster), the robot walks to a point of it
    #: that fits and moves keep the clearance (:mod:`quadgsl.terrain.navgrid`); ``"dilate"`` — a
    #: cell is blocked where obstacles dilated by the footprint radius touch it, the robot walks
    #: to cell centres.
    nav_grid: str = "clearance"
    #: Field time at launch (s): the paper starts the robot after 30 s of gas dispersion.
    launch_offset_s: float = 30.0
    #: Decision budget: the grid environment's 450-step episode limit (paper, training).
    max_steps: int = 450
    #: Simulated-time cap (s): a safety net only — 450 decisions at up to 8 s each, so the decision
    #: budget (as in the grid environment) is what ends a long search, not this cap.
    time_limit_s: float = 3600.0
    #: Walking speed command (m/s): the grid environment's (EnvConfig.speed).
    speed: float = 0.2
    #: Bound (m/s) on |vx| + |vy| of the body command: on a faster diagonal command such as
    #: (0.14, 0.14) m/s the trot's yaw runs away and the robot tips over on flat ground, while
    #: 0.2 m/s along either axis and (0.1, 0.1) m/s are steady.
    max_l1_speed: float = 0.2
    #: Position gain (1/s) of the approach: speed = min(speed, k·distance), slows down over the last
    #: 0.13 m so the direction change at a cell happens slowly (fewer upsets of the trot).
    position_gain: float = 1.5
    #: Minimum speed (m/s) on the approach so the gait never stalls short of the target.
    min_speed: float = 0.05
    #: Yaw-rate feedback gain (1/s) holding the start yaw (the body is not turned).
    yaw_gain: float = 1.0
    #: Yaw-rate command limit (rad/s): small corrections only.
    max_yaw_rate: float = 0.4
    #: Yaw error (rad) beyond which the robot stops translating and only turns back: a yaw runaway
    #: of the trot (~2 rad/s once |yaw| passes ~0.3 rad while walking) ends in a fall.
    yaw_pause: float = 0.25
    #: Arrival tolerance (m): trunk within this of the cell centre counts as arrived (about a
    #: third of a foot step; well inside the 0.5 m cell).
    arrive_tolerance: float = 0.07
    #: Dwell (s) at each reached cell centre before the next decision, stepping in place: the trot
    #: tips over on abrupt command reversals at full speed; the real robot stops to
    #: sample too. The dwell's samples count toward the cell's reading.
    dwell_s: float = 0.5
    #: Radius (m) around the target centre inside which samples make the cell's recorded reading.
    reading_radius: float = 0.15
    #: Time (s) allowed to reach one neighbouring cell (a diagonal 0.71 m needs ~3 s at 0.25 m/s).
    cell_timeout_s: float = 20.0
    #: Standing time (s) before launch: let the robot settle on the uneven ground.
    settle_s: float = 1.0
    #: What the baselines assume of the gas sensor: ``"robot"`` — the detection threshold
    #: derived from the robot's sensor and infotaxis's plume model from the scenario, as in the
    #: grid environment (:func:`quadgsl.search.sensing.sensed_params`); ``"ideal"`` — the fixed
    #: constants of ``BaselineParams`` (0.2 ppm). The robot always reads its real sensors.
    sensing: str = "robot"
    #: Observation window (cells) the mission expects of a DQN policy; None = the policy's own.
    window: int | None = None
    #: Impose rough ground (the scenario format's default ``[terrain]`` bumps over the whole map) on
    #: a scenario that has no ``[terrain]`` table, so that held-out maps are rugged too.
    rough_default: bool = False
    #: Trajectory log rate (Hz) for plots, fall checks and path length.
    log_hz: float = 20.0
    #: Moving-average window (s) of the logged path before its length is taken: the trunk's lateral
    #: sway on the trot has a period of ~0.6 s (two 0.3 s gait periods), which is not
    #: distance travelled (:func:`path_length`).
    path_smoothing_s: float = 0.6
    #: What the robot knows of itself: ``"estimated"`` — the controller reads the IMU with noise
    #: and bias and a noisy body velocity (:mod:`quadgsl.control.estimator`), and the mission logic
    #: (cell reading radius, arrival, approach, dwell) a believed pose = truth + a slowly varying
    #: error (:mod:`quadgsl.sim.localization`); ``"ideal"`` — the simulator's truth for both.
    #: Success, path length and the final distance are judged on the truth either way.
    state: str = "estimated"
    #: Believed-pose error σ per axis (m) and in yaw (deg), AMCL-class on a known map; modelled
    #: range [0, 0.5] m and [0, 30]°.
    pose_sigma_xy: float = 0.05
    pose_sigma_yaw_deg: float = 2.0
    #: Correlation time (s) of the pose error (an Ornstein-Uhlenbeck process): it drifts over a few
    #: cells (~3 s each), not from one control period to the next.
    pose_tau_s: float = 5.0
    #: Video: simulated seconds per video second (a 2-minute mission → a 24 s clip).
    video_speedup: float = 5.0
    #: Video frame rate (frames per video second): 4 frames per simulated second at 5x, ~70 ms each.
    video_fps: int = 20
    #: Most filaments drawn per frame (subsampled): keeps rendering fast.
    video_max_filaments: int = 300
    #: Trajectory points drawn per frame (the whole path so far, subsampled).
    video_trail_points: int = 200

    def __post_init__(self) -> None:
        check_state(self.state, "mission.state")
        check_pose_noise(self.pose_sigma_xy, self.pose_sigma_yaw_deg, self.pose_tau_s)

    @property
    def pose_sigma_yaw(self) -> float:
        """The yaw-error σ (rad)."""
        return math.radians(self.pose_sigma_yaw_deg)
