"""The walker's energy log: per control period, the mechanical and electrical power of the 12
servos and which of them sit at their torque limit (:class:`EnergyMeter`).

Columns (:data:`ENERGY_FIELDS`), from the physics steps of the period (:class:`EnergyMeter`: all
of them, or one at an evenly cycling phase; the walk log's ``power`` column samples the last step
only):

* ``mech_power`` (W): ``Σ max(0, τ_net ω)`` over the 12 joints, ``τ_net`` the net joint torque
  = actuator force + passive force (the joint damping that stands in for the motor's back-EMF,
  the robot's only passive force) + the friction-loss constraint force; the positive work the
  servos deliver to the links;
* ``elec_power`` (W): ``Σ`` of :func:`quadgsl.robot.servo_power.servo_electrical_power` over the
  12 servos (copper loss + back-EMF power, no regeneration);
* ``sat_abduction``, ``sat_hip``, ``sat_knee``: the fraction (0, 0.25, ..., 1) of the four joints
  of that kind whose actuator force is at the torque limit.

NaN in every column when the walker does not log power (``WalkParams(log_power_slip=False)``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from quadgsl.control._jit import jit
from quadgsl.robot.params import JOINT_KINDS, ServoParams
from quadgsl.robot.servo_power import positive_power, servo_electrical_power

__all__ = ["ENERGY_FIELDS", "EnergyMeter", "add_step_energy"]

#: The energy log columns, in order.
ENERGY_FIELDS = ("mech_power", "elec_power") + tuple(f"sat_{k}" for k in JOINT_KINDS)
_COL = {n: i for i, n in enumerate(ENERGY_FIELDS)}
#: Relative margin under the force limit that counts as "at the limit" (MuJoCo clips exactly).
_SAT_MARGIN = 1e-9

#: Advance per period (the golden ratio's fractional part) of the sampled step's phase.
_PHASE_STEP = (math.sqrt(5.0) - 1.0) / 2.0

_positive_power = jit(positive_power)
_electrical_power = jit(servo_electrical_power)


@jit
def add_step_energy(
    sums: np.ndarray,
    force: np.ndarray,
    passive: np.ndarray,
    dof_vel: np.ndarray,
    friction_force: np.ndarray,
    friction_joint: np.ndarray,
    net: np.ndarray,
    servo: np.ndarray,
) -> None:
    """Add one physics step's :data:`ENERGY_FIELDS` values to ``sums (5,)``, compiled: the
    servos' actuator ``force``, ``passive`` force (their damping) and ``dof_vel``, all ``(12,)`` in
    ctrl order; the dof friction-loss rows' ``friction_force (nf,)`` with ``friction_joint (nf,)``
    the servo index of each row (-1: not a servo); ``net (12,)`` is scratch; ``servo`` = (torque
    limit, damping, gear efficiency)."""
    nj = force.shape[0]
    for j in range(nj):
        net[j] = force[j] + passive[j]
    for i in range(friction_force.shape[0]):
        j = friction_joint[i]
        if j >= 0:
            net[j] += friction_force[i]
    limit, damping, efficiency = servo[0], servo[1], servo[2]
    at_limit = limit * (1.0 - _SAT_MARGIN)
    mech = elec = 0.0
    s0 = s1 = s2 = 0.0
    for j in range(nj):
        w = dof_vel[j]
        mech += _positive_power(net[j], w)
        elec += _electrical_power(force[j] + passive[j], w, damping, efficiency)
        if abs(force[j]) >= at_limit:
            k = j % 3
            if k == 0:
                s0 += 1.0
            elif k == 1:
                s1 += 1.0
            else:
                s2 += 1.0
    per_kind = nj / 3
    sums[0] += mech
    sums[1] += elec
    sums[2] += s0 / per_kind
    sums[3] += s1 / per_kind
    sums[4] += s2 / per_kind


class EnergyMeter:
    """The energy table ``buf (capacity, len(ENERGY_FIELDS))`` of a walker, row ``k`` for the
    walk log's row ``k``: the mean over the physics steps of that control period.

    ``stepping(mj_step, substeps)`` wraps MuJoCo's step so that physics steps add their values to
    running sums, and :meth:`record` writes the mean of the sums into row ``n`` and starts the next
    period. The servo's torque and speed change within a control period (sampling its last step
    alone reads 25 % less power and a fifth of the hip saturation), so either every step is added
    (``every_step=True``: exact, one compiled call per step) or one step per period whose index
    within the period advances by the golden ratio from period to period: it visits every
    phase of the period evenly and never locks onto a periodic gait, so means over many periods
    equal the every-step means (a row alone is one sample).
    """

    def __init__(
        self,
        world: Any,
        servo: ServoParams,
        dof: slice | np.ndarray,
        act: slice | np.ndarray,
        capacity: int,
    ) -> None:
        self.buf = np.full((max(16, capacity), len(ENERGY_FIELDS)), np.nan)
        self._data = data = world.data
        self._force = data.actuator_force[act]
        self._passive = data.qfrc_passive[dof]
        self._vel = data.qvel[dof]
        # MuJoCo orders the constraint rows equality, dof friction (by dof), tendon friction, ...:
        # the servo index of each dof friction-loss row
        servo_dofs = [int(i) for i in np.asarray(world.joint_qvel_adr)]
        frictional = [int(i) for i in np.nonzero(np.asarray(world.model.dof_frictionloss) > 0)[0]]
        self._friction_joint = np.array(
            [servo_dofs.index(i) if i in servo_dofs else -1 for i in frictional], dtype=np.int64
        )
        self._nf = len(frictional)
        self._net = np.zeros(self._vel.shape[0])
        self._sums = np.zeros(len(ENERGY_FIELDS))
        self._count = self._period = self._k = self._sample = 0
        self._substeps = 1
        self._servo = np.array([servo.force_limit, servo.damping, servo.gear_efficiency], float)

    def add(self) -> None:
        """Add the current MjData's values (after a physics step) to the running sums."""
        d = self._data
        lo = d.ne
        add_step_energy(
            self._sums,
            self._force,
            self._passive,
            self._vel,
            d.efc_force[lo : lo + self._nf],
            self._friction_joint,
            self._net,
            self._servo,
        )
        self._count += 1

    def stepping(
        self, mj_step: Callable[..., None], substeps: int, every_step: bool = False
    ) -> Callable[..., None]:
        """``mj_step(m, d, nstep=1)`` that adds the energy values of the physics steps to the
        running sums: of every step (``every_step``), or of one step per control period of
        ``substeps`` steps, its index within the period advancing by the golden ratio each period
        (class docstring)."""
        add = self.add
        self._substeps = int(substeps)
        if every_step:

            def step_all(m: Any, d: Any, nstep: int = 1) -> None:
                for _ in range(nstep):
                    mj_step(m, d)
                    add()

            return step_all

        def step_sampled(m: Any, d: Any, nstep: int = 1) -> None:
            k, s = self._k, self._sample
            if k <= s < k + nstep:
                first = s - k + 1
                mj_step(m, d, first)
                add()
                if nstep > first:
                    mj_step(m, d, nstep - first)
            else:
                mj_step(m, d, nstep)
            self._k = k + nstep

        return step_sampled

    def record(self, n: int) -> None:
        """Write the mean of the running sums into row ``n`` (the table grows when needed; NaN
        when no step was added) and start the next period."""
        while n >= len(self.buf):
            self.buf = np.concatenate([self.buf, np.full_like(self.buf, np.nan)])
        if self._count:
            np.divide(self._sums, self._count, out=self.buf[n])
        else:
            self.buf[n] = np.nan
        self._sums[:] = 0.0
        self._count = 0
        self._period += 1
        self._k = 0
        self._sample = int((self._period * _PHASE_STEP) % 1.0 * self._substeps)

    def clear(self) -> None:
        """Mark every row as not measured (NaN) and restart the sums and the sampled phase."""
        self.buf[:] = np.nan
        self._sums[:] = 0.0
        self._count = self._period = self._k = self._sample = 0

    def column(self, name: str, n: int) -> np.ndarray:
        """The first ``n`` rows of column ``name`` (a view)."""
        return self.buf[:n, _COL[name]]

    def as_dict(self, n: int) -> dict[str, np.ndarray]:
        """``{name: (n,)}`` copies of the first ``n`` rows of every column."""
        return {name: self.buf[:n, i].copy() for i, name in enumerate(ENERGY_FIELDS)}
