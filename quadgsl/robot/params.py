"""Every geometric, inertial and servo number of the quadgsl_servo robot, in one frozen dataclass.

The MJCF file ``assets/mjcf/quadgsl_servo/robot.xml`` carries the same numbers (a test checks that
the compiled model agrees with :class:`RobotParams`); the controller's kinematics read them from
here and never re-type them. Frames: trunk frame x forward, y left, z up, origin at the trunk
centre. Units: SI (m, kg, rad, N·m, N·m·s/rad, kg·m²).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: Leg names in ``data.ctrl`` order.
LEGS: tuple[str, ...] = ("FL", "FR", "RL", "RR")
#: Joint kinds per leg, in ``data.ctrl`` order.
JOINT_KINDS: tuple[str, ...] = ("abduction", "hip", "knee")
#: The 12 joint / actuator names in ``data.ctrl`` order (FL, FR, RL, RR) × (abduction, hip, knee).
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)


def leg_signs(leg: str) -> tuple[float, float]:
    """``(sx, sy)``: +1 for a front / left leg, -1 for a rear / right leg."""
    return (1.0 if leg[0] == "F" else -1.0), (1.0 if leg[1] == "L" else -1.0)


@dataclass(frozen=True)
class ServoParams:
    """A 30 kg·cm-class hobby servo (e.g. DS3230/DS3235 class) as a MuJoCo position actuator,
    with the DC-motor constants behind it (:mod:`quadgsl.robot.servo_power`).

    Sources: docs/references.md (open_duck_mini_v2 identified STS3215 values kp 6.55, ±3.57 N·m,
    damping 0.65, frictionloss 0.083, armature 0.027; Pupper: kp 300, 3.0 N·m, damping ~1.05);
    the motor constants and their derivation are in docs/body.md (*Servo and energetics*).
    """

    #: Stall torque 30 kg·cm = 2.94 N·m (data-sheet class of the 20–35 kg·cm servos; Pupper: 3 N·m).
    force_limit: float = 2.94
    #: Position gain. Between open_duck's soft 6.55 and Pupper's stiff 300: stiff enough to stand
    #: with < 1 cm sag under 2.3 kg (knee load ≈ 0.5 N·m → 0.02 rad error), soft enough that a trot
    #: footfall does not saturate the torque limit at once (saturation error 0.12 rad).
    kp: float = 25.0
    #: Passive joint damping (back-EMF): stall torque / no-load speed ≈ 2.94 N·m / 7 rad/s
    #: (0.15 s/60°) ≈ 0.42; the same order as open_duck's identified 0.65. For a DC motor it is
    #: η K² / R (output-referred back-EMF constant K, winding resistance R, gear efficiency η).
    damping: float = 0.45
    #: Gear-train dry friction: about open_duck's identified 0.083.
    frictionloss: float = 0.08
    #: Gear ratio of the servo's spur train (motor turns per output turn): the 20–35 kg·cm class
    #: runs a ~15 000 rpm (at 7 V) can motor down to ~0.15 s/60° (6.5 rad/s), i.e. ~1:250–1:350
    #: (Feetech STS3215: 1:345).
    gear_ratio: float = 300.0
    #: Rotor inertia of the servo's motor (kg·m²): a 130-size iron-core rotor of ~8 g at ~5.5 mm
    #: radius, J ≈ m r² / 2 ≈ 1.1e-7 kg·m² (coreless 16 mm rotors: 0.5–1 g·cm²).
    rotor_inertia: float = 1.1e-7
    #: Lumped efficiency of the gear train at stall: stall torque / (K · stall current) of the
    #: Feetech STS3215 data sheet (2.94 N·m, 12 V, 0.222 s/60°, 2.7 A → 0.43).
    gear_efficiency: float = 0.43
    #: Supply voltage (V): the 2S LiPo in the trunk, 7.4 V nominal; it fixes K = V / no-load
    #: speed and hence the currents (not the power estimate, which needs only η and the damping).
    supply_voltage: float = 7.4

    @property
    def armature(self) -> float:
        """Reflected rotor inertia (kg·m²) = rotor inertia × gear ratio² (MuJoCo joint armature;
        1.1e-7 × 300² ≈ 0.0099). open_duck identified 0.027 for the STS3215, which lumps in the
        gear-train inertia and the servo's own position-loop dynamics."""
        return self.rotor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class RobotParams:
    """Geometry, masses, servo and stance numbers of the 12-servo quadruped (see the module doc)."""

    #: Trunk box full size (length x, width y, height z): a 0.30 m printed body with the four
    #: abduction servos, battery and electronics inside.
    trunk_size: tuple[float, float, float] = (0.30, 0.12, 0.07)
    #: Trunk mass: printed shell 0.45 + 4 abduction servos 0.26 + 2S LiPo 0.25 +
    #: SBC/driver/sensors 0.34.
    trunk_mass: float = 1.30
    #: Hip-link mass: the hip servo (0.065) and its printed bracket (0.035).
    hip_link_mass: float = 0.10
    #: Thigh mass: the knee servo (0.065) and the printed thigh (0.035), centre of mass near top.
    thigh_mass: float = 0.10
    #: Calf (shank + rubber foot) mass.
    calf_mass: float = 0.05
    #: |x| of the hip links (abduction axes) from the trunk centre.
    hip_x: float = 0.12
    #: |y| of the hip links from the trunk centre.
    hip_y: float = 0.06
    #: Lateral offset between the abduction axis and the leg plane (|y| of the thigh, hip link).
    abduction_offset: float = 0.05
    #: Thigh length (hip pitch axis to knee axis).
    thigh_length: float = 0.11
    #: Shank length (knee axis to foot centre).
    shank_length: float = 0.13
    #: Foot sphere radius.
    foot_radius: float = 0.015
    #: Radius of the foot touch-sensor site (slightly larger than the foot so contacts fall inside).
    foot_site_radius: float = 0.02
    #: Foot sliding friction: rubber-tipped foot on wood/concrete (Go1: 0.8, dm_control toes: 1.5).
    foot_friction: float = 0.9
    #: Joint ranges (rad): abduction ±0.6 (brackets hit the trunk beyond), hip −1.2..2.4 (full
    #: swing around the 0.8 stance), knee −2.7..0 (knees point backward: negative only).
    abduction_range: tuple[float, float] = (-0.6, 0.6)
    hip_range: tuple[float, float] = (-1.2, 2.4)
    knee_range: tuple[float, float] = (-2.7, 0.0)
    #: Nominal standing pose per leg (abduction, hip, knee) — foot ≈ under the hip, body ≈ 0.19 m.
    stance_pose: tuple[float, float, float] = (0.0, 0.8, -1.5)
    #: Extra clearance added to the spawn height so the feet start just above the ground.
    spawn_clearance: float = 0.01
    #: Gas-sensor (e-nose) site: front of the trunk top, 1 cm above the shell.
    enose_pos: tuple[float, float, float] = (0.13, 0.0, 0.045)
    #: Anemometer on a 0.11 m mast above the trunk top, behind the centre (clear of leg swing).
    anemometer_pos: tuple[float, float, float] = (-0.06, 0.0, 0.155)
    #: Margin added to the footprint radius for the navigation grid (trunk sway, step overshoot).
    footprint_margin: float = 0.05
    #: Thigh and shank collision capsules (against the world, not the robot itself). Off: only the
    #: feet and the trunk collide, and the legs pass through obstacles.
    leg_collisions: bool = True
    servo: ServoParams = field(default_factory=ServoParams)

    # -- derived quantities -----------------------------------------------------------------
    @property
    def total_mass(self) -> float:
        """Total mass (kg)."""
        return self.trunk_mass + 4 * (self.hip_link_mass + self.thigh_mass + self.calf_mass)

    def hip_position(self, leg: str) -> np.ndarray:
        """(3,) position of ``leg``'s hip link (abduction axis) in the trunk frame."""
        sx, sy = leg_signs(leg)
        return np.array([sx * self.hip_x, sy * self.hip_y, 0.0])

    def thigh_offset(self, leg: str) -> np.ndarray:
        """(3,) position of ``leg``'s thigh (hip pitch axis) in its hip link."""
        return np.array([0.0, leg_signs(leg)[1] * self.abduction_offset, 0.0])

    def stance_joint_angles(self) -> np.ndarray:
        """(12,) nominal standing joint angles in ``data.ctrl`` order."""
        return np.tile(np.asarray(self.stance_pose, dtype=float), len(LEGS))

    def stance_foot_in_leg(self) -> np.ndarray:
        """(3,) foot centre in the hip-link frame (left-leg sign of y) at the stance pose."""
        _, hip, knee = self.stance_pose
        x = -self.thigh_length * math.sin(hip) - self.shank_length * math.sin(hip + knee)
        z = -self.thigh_length * math.cos(hip) - self.shank_length * math.cos(hip + knee)
        return np.array([x, self.abduction_offset, z])

    @property
    def stance_height(self) -> float:
        """Trunk-centre height above flat ground at the stance pose (m): foot depth + foot
        radius."""
        return float(-self.stance_foot_in_leg()[2] + self.foot_radius)

    @property
    def footprint_radius(self) -> float:
        """Radius (m) of the disc that holds the robot for the navigation grid: half the diagonal of
        the stance foot polygon (or the trunk's half-diagonal when larger) plus a margin."""
        foot = self.stance_foot_in_leg()
        half_x = self.hip_x + abs(foot[0])
        half_y = self.hip_y + self.abduction_offset + self.foot_radius
        feet = math.hypot(half_x, half_y)
        trunk = math.hypot(self.trunk_size[0] / 2, self.trunk_size[1] / 2)
        return max(feet, trunk) + self.footprint_margin

    def joint_range(self, kind: str) -> tuple[float, float]:
        """Range (rad) of the joint kind ``abduction|hip|knee``."""
        return {"abduction": self.abduction_range, "hip": self.hip_range, "knee": self.knee_range}[
            kind
        ]


DEFAULT_PARAMS = RobotParams()
