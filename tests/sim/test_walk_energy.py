"""The walker's energy log and metrics: net joint power, the electrical estimate, saturation."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from quadgsl.robot.params import DEFAULT_PARAMS
from quadgsl.robot.servo_power import positive_power, servo_electrical_power
from quadgsl.robot.world import build_world
from quadgsl.sim.walk import Walker, WalkParams, run_walk
from quadgsl.sim.walk_energy import ENERGY_FIELDS, EnergyMeter, add_step_energy

SERVO = DEFAULT_PARAMS.servo
_SERVO_ARR = np.array([SERVO.force_limit, SERVO.damping, SERVO.gear_efficiency])


def test_add_step_energy_counts_saturation_per_joint_kind():
    force = np.zeros(12)
    force[[0, 3]] = SERVO.force_limit  # two abduction servos at +limit
    force[[2, 5, 8, 11]] = -SERVO.force_limit  # every knee at -limit
    force[1] = 0.9 * SERVO.force_limit  # a hip below the limit
    sums = np.zeros(len(ENERGY_FIELDS))
    zeros = np.zeros(12)
    add_step_energy(
        sums, force, zeros, zeros, np.zeros(0), np.zeros(0, np.int64), zeros.copy(), _SERVO_ARR
    )
    assert sums[ENERGY_FIELDS.index("sat_abduction")] == 0.5
    assert sums[ENERGY_FIELDS.index("sat_hip")] == 0.0
    assert sums[ENERGY_FIELDS.index("sat_knee")] == 1.0


def test_add_step_energy_uses_the_net_joint_torque():
    rng = np.random.default_rng(1)
    force, passive, vel = rng.normal(size=(3, 12))
    fric = rng.normal(size=12) * 0.05
    rows = np.arange(12, dtype=np.int64)[::-1].copy()  # row i acts on servo 11 - i
    sums = np.zeros(len(ENERGY_FIELDS))
    add_step_energy(sums, force, passive, vel, fric, rows, np.zeros(12), _SERVO_ARR)
    net = force + passive + fric[::-1]
    assert sums[0] == pytest.approx(sum(positive_power(t, w) for t, w in zip(net, vel)))
    elec = sum(
        servo_electrical_power(t, w, SERVO.damping, SERVO.gear_efficiency)
        for t, w in zip(force + passive, vel)
    )
    assert sums[1] == pytest.approx(elec)


def test_energy_row_is_the_mean_over_the_physics_steps():
    world = build_world()
    walker = Walker(world)
    for _ in range(30):
        walker.step((0.2, 0.0, 0.0))
    d, m = world.data, world.model
    meter = EnergyMeter(world, SERVO, walker._dof, walker._act, 4)
    act, dof = walker._act, walker._dof
    step = meter.stepping(mujoco.mj_step, walker.substeps, every_step=True)
    expected = []
    for _ in range(3):
        step(m, d)
        f = np.zeros(12)
        for i in range(d.ne, d.ne + d.nf):
            f[int(d.efc_id[i]) - dof.start] = d.efc_force[i]
        net = d.actuator_force[act] + d.qfrc_passive[dof] + f
        expected.append(sum(positive_power(t, w) for t, w in zip(net, d.qvel[dof])))
    meter.record(0)
    assert meter.column("mech_power", 1)[0] == pytest.approx(np.mean(expected))
    # the robot's only passive force is the servo damping (the electrical model's back-EMF)
    np.testing.assert_array_equal(d.qfrc_passive[dof], d.qfrc_damper[dof])


def test_sampled_step_per_period_gives_the_every_step_means():
    """One physics step per control period at a golden-ratio phase: the same trajectory and, over
    a walk, the same means as every step (within 3 % / 1 point of saturation)."""
    runs = [
        run_walk("flat", (0.2, 0.0, 0.0), 6.0, 0, params=WalkParams(energy_every_step=every))
        for every in (True, False)
    ]
    exact, sampled = (r.metrics for r in runs)
    np.testing.assert_array_equal(runs[0].logs["x"], runs[1].logs["x"])
    for k in ("mech_power_w", "electrical_power_w"):
        assert sampled[k] == pytest.approx(exact[k], rel=0.03)
    for k in ("saturation", "saturation_hip", "saturation_knee"):
        assert abs(sampled[k] - exact[k]) < 0.01


def test_sampled_phase_visits_every_step_of_the_period():
    world = build_world()
    walker = Walker(world)
    meter = walker.energy
    seen = []
    for _ in range(40):
        seen.append(meter._sample)
        walker.step((0.0, 0.0, 0.0))
    assert set(seen) == set(range(walker.substeps))
    assert max(np.bincount(seen)) - min(np.bincount(seen)) <= 2


def test_walk_metrics_report_the_energetics():
    res = run_walk("flat", (0.2, 0.0, 0.0), seconds=4.0, seed=0)
    m = res.metrics
    for k in ("mech_power_w", "electrical_power_w", "abs_actuator_power_w"):
        assert m[k] > 0
    assert m["mech_power_w"] < m["electrical_power_w"]
    assert m["cost_of_transport"] == pytest.approx(
        m["mech_power_w"] / m["electrical_power_w"] * m["electrical_cot"]
    )
    kinds = [m[f"saturation_{k}"] for k in ("abduction", "hip", "knee")]
    assert all(0.0 <= s <= 1.0 for s in kinds)
    assert m["saturation"] == pytest.approx(np.mean(kinds))
    assert set(ENERGY_FIELDS) <= set(res.logs) and len(res.logs["mech_power"]) == 400


def test_no_energetics_without_power_logging():
    walker = Walker(build_world(), params=WalkParams(log_power_slip=False))
    for _ in range(30):
        walker.step((0.1, 0.0, 0.0))
    assert np.isnan(walker.energy.buf[: walker.log.n]).all()
    m = walker.metrics((0.1, 0.0, 0.0), startup_s=0.0)
    for k in (
        "mech_power_w",
        "electrical_power_w",
        "electrical_cot",
        "saturation",
        "saturation_knee",
    ):
        assert m[k] is None


@pytest.mark.slow
def test_servos_mostly_below_their_torque_limit_at_0_2_m_s():
    """The body's target: at most 10 % of servo samples at the torque limit at 0.2 m/s, flat."""
    m = run_walk("flat", (0.2, 0.0, 0.0), seconds=20.0, seed=0).metrics
    assert m["saturation"] <= 0.10 and not m["fell"]
