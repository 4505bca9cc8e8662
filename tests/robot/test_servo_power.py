"""The servo's DC-motor model: constants implied by ServoParams and the power formulas."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quadgsl.robot.params import DEFAULT_PARAMS, ServoParams
from quadgsl.robot.servo_power import ServoElectrics, positive_power, servo_electrical_power

SERVO = DEFAULT_PARAMS.servo


def test_constants_reproduce_the_simulated_servo():
    e = ServoElectrics.from_params(SERVO)
    eta, k, r = SERVO.gear_efficiency, e.back_emf_constant, e.winding_resistance
    assert math.isclose(eta * k * k / r, SERVO.damping)  # b = η K² / R
    assert math.isclose(eta * k * e.stall_current, SERVO.force_limit)  # τ_stall = η K I_stall
    assert math.isclose(e.no_load_speed * k, SERVO.supply_voltage)  # ω0 = V / K
    assert math.isclose(e.motor_torque_constant * SERVO.gear_ratio, k)
    assert math.isclose(e.stall_power, SERVO.supply_voltage * e.stall_current)


def test_sts3215_data_sheet_gives_its_identified_damping():
    """Feetech STS3215 data sheet (12 V, 30 kg·cm, 0.222 s/60°, 2.7 A stall): the DC-motor damping
    η K² / R it implies is the 0.65 N·m·s/rad open_duck identified, within 10 %."""
    w0 = (math.pi / 3) / 0.222
    k = 12.0 / w0
    r = 12.0 / 2.7
    eta = 2.94 / (k * 2.7)
    assert math.isclose(eta, SERVO.gear_efficiency, abs_tol=0.005)
    assert abs(eta * k * k / r - 0.65) < 0.065


def test_armature_is_the_reflected_rotor_inertia():
    s = ServoParams(rotor_inertia=2e-7, gear_ratio=250.0)
    assert math.isclose(s.armature, 2e-7 * 250.0**2)
    assert 0.005 <= SERVO.armature <= 0.015


def test_electrical_power_is_copper_loss_plus_back_emf_power():
    e = ServoElectrics.from_params(SERVO)
    b, eta = SERVO.damping, SERVO.gear_efficiency
    rng = np.random.default_rng(0)
    for tau, w in rng.uniform([-3, -7], [3, 7], (200, 2)):
        current = tau / (eta * e.back_emf_constant)
        expected = current**2 * e.winding_resistance + e.back_emf_constant * current * w
        assert servo_electrical_power(tau, w, b, eta) == pytest.approx(max(expected, 0.0))
    # stall at full torque draws V · I_stall; free running (no torque) draws nothing
    assert servo_electrical_power(SERVO.force_limit, 0.0, b, eta) == pytest.approx(e.stall_power)
    assert servo_electrical_power(0.0, 5.0, b, eta) == 0.0
    # a servo braked hard (generating more than its copper loss) returns nothing to the battery
    assert servo_electrical_power(-1.0, 6.0, b, eta) == 0.0


def test_positive_power():
    assert positive_power(2.0, 3.0) == 6.0
    assert positive_power(-2.0, 3.0) == 0.0 and positive_power(2.0, -3.0) == 0.0


def test_model_carries_the_reflected_inertia():
    from quadgsl.robot.world import build_world

    p = dataclasses.replace(DEFAULT_PARAMS, servo=ServoParams(rotor_inertia=1.5e-7))
    m = build_world(params=p).model
    dofs = m.jnt_dofadr[1:]
    np.testing.assert_allclose(m.dof_armature[dofs], p.servo.armature)


def test_stand_alone_scene_has_the_same_servo_joints():
    from quadgsl.robot.model import SCENE_XML, load_scene_model

    s = load_scene_model(SCENE_XML)
    dofs = s.jnt_dofadr[1:]
    np.testing.assert_allclose(s.dof_armature[dofs], SERVO.armature)
    np.testing.assert_allclose(s.dof_damping[dofs], SERVO.damping)
    np.testing.assert_allclose(s.dof_frictionloss[dofs], SERVO.frictionloss)
