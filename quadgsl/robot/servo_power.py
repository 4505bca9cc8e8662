"""Servo energetics: the DC-motor model behind the MuJoCo servo, and the power it draws.

The simulated servo is a position actuator (torque ``τ_a = kp (q* − q)`` clipped to ±stall torque)
plus a passive joint damping ``b`` and friction loss. Both come from a DC motor behind a gear
train (output-referred back-EMF constant ``K = N K_t`` (V·s/rad = N·m/A), winding resistance ``R``,
lumped gear efficiency ``η``): at duty-cycle voltage ``V`` the motor delivers

``τ_em = η K (V − K ω) / R = τ_a − b ω``  with  ``τ_a = η K V / R``  and  ``b = η K² / R``,

so the actuator clip ``|τ_a| ≤ τ_stall`` is the full supply voltage, and ``b = τ_stall / ω_0``
(no-load speed ``ω_0 = V_supply / K``). The winding current is ``I = τ_em / (η K)``; the power
drawn from the supply is ``V I = I² R + K I ω``, which with ``b = η K² / R`` becomes

``P_el = (τ_em² / b + τ_em ω) / η``,

independent of the supply voltage (it fixes only ``K``, ``R`` and the currents,
:class:`ServoElectrics`). A servo whose ``P_el`` is negative (the motor braking harder than its
copper loss) is counted as 0: a hobby servo's H-bridge does not return energy to the battery.

The mechanical power delivered to the links is the net joint torque (actuator + damping +
friction loss) times the joint speed, counted where positive (:func:`positive_power`).
All functions are plain scalar Python (the walker compiles them with numba).
"""

from __future__ import annotations

from dataclasses import dataclass

from quadgsl.robot.params import ServoParams

__all__ = ["ServoElectrics", "positive_power", "servo_electrical_power"]


def servo_electrical_power(tau_em: float, omega: float, damping: float, efficiency: float) -> float:
    """Power (W, >= 0) one servo draws from its supply: ``max(0, (τ_em²/b + τ_em ω) / η)`` for the
    motor's output torque ``tau_em = τ_a − b ω`` (N·m), joint speed ``omega`` (rad/s), damping
    ``b`` (N·m·s/rad, > 0) and gear efficiency ``η`` (module docstring)."""
    p = (tau_em * tau_em / damping + tau_em * omega) / efficiency
    return p if p > 0.0 else 0.0


def positive_power(tau: float, omega: float) -> float:
    """Positive part (W) of the mechanical power ``τ ω`` of a torque on a joint."""
    p = tau * omega
    return p if p > 0.0 else 0.0


@dataclass(frozen=True)
class ServoElectrics:
    """The DC-motor constants implied by a :class:`ServoParams` (module docstring): ``no_load_speed
    = τ_stall / b`` (rad/s at the output), ``back_emf_constant = V / ω_0`` (output-referred K,
    V·s/rad), ``motor_torque_constant = K / N`` (N·m/A at the motor), ``winding_resistance = η K²
    / b`` (Ω), ``stall_current = τ_stall / (η K)`` (A), ``stall_power = V · I_stall`` (W)."""

    no_load_speed: float
    back_emf_constant: float
    motor_torque_constant: float
    winding_resistance: float
    stall_current: float
    stall_power: float

    @classmethod
    def from_params(cls, servo: ServoParams) -> ServoElectrics:
        """The constants of ``servo``."""
        w0 = servo.force_limit / servo.damping
        k = servo.supply_voltage / w0
        i_stall = servo.force_limit / (servo.gear_efficiency * k)
        return cls(
            no_load_speed=w0,
            back_emf_constant=k,
            motor_torque_constant=k / servo.gear_ratio,
            winding_resistance=servo.gear_efficiency * k * k / servo.damping,
            stall_current=i_stall,
            stall_power=servo.supply_voltage * i_stall,
        )
