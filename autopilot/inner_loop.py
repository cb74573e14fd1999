"""The autopilot's fast part as compiled functions on flat arrays: strapdown, cascaded PID, mixer.

A real autopilot runs rate control fast and navigation slower (PX4: rate loop
at the gyro rate, position control and navigation at tens of Hz). Here the
fast part is what must see every IMU sample:

* :func:`autopilot.estimator.propagate_imu` — the strapdown (500 Hz), which
  also says when the filterpy cycle (25 Hz) is due;
* :func:`motor_command` — the cascaded PID (position -> velocity -> attitude
  -> rate) and the mixer on the latest estimate, or idle / off (500 Hz).

A simulator composes them with its physics in one numba kernel over the steps
between slow events and runs the slow part (filter cycle, other sensors,
navigation, telemetry) in Python at those events. :class:`InnerLoopArrays`
holds the flat arrays the functions read and write, taken from an
:class:`~autopilot.estimator.Estimator` and a
:class:`~autopilot.control.Controller`; :meth:`InnerLoopArrays.set_command`
writes what navigation decided.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from autopilot.control import Controller, control_step
from autopilot.estimator import STATE_POS as EST_POS
from autopilot.estimator import STATE_QUAT as EST_QUAT
from autopilot.estimator import STATE_RATE as EST_RATE
from autopilot.estimator import STATE_VEL as EST_VEL
from autopilot.estimator import Estimator, propagate_imu
from autopilot.messages import ImuSample, Setpoint

# Command array layout (float64[CMD_SIZE]): what navigation last decided.
CMD_POS = 0  # 0:3 setpoint position ENU, m
CMD_VEL = 3  # 3:6 setpoint velocity, m/s
CMD_ACC = 6  # 6:9 setpoint acceleration, m/s^2
CMD_YAW = 9  # setpoint yaw, rad
CMD_AGE = 10  # time since navigation gave the setpoint, s (the PID moves it along its velocity)
CMD_MOTORS = 11  # MOTORS_OFF, MOTORS_IDLE or MOTORS_FLY
CMD_IDLE_RPM = 12  # rotor speed when armed on the ground
CMD_SIZE = 13

MOTORS_OFF, MOTORS_IDLE, MOTORS_FLY = 0.0, 1.0, 2.0


@njit(cache=True)
def motor_command(est, cmd, G, A, M, info, dt_s, out_rpm):
    """Rotor speeds for one step from the estimator's nominal state ``est`` and the command array.

    Flying: the cascaded PID on the setpoint moved along its velocity by its
    age, which then grows by ``dt_s``; idle: every rotor at the idle speed; off: 0.
    """
    mode = cmd[CMD_MOTORS]
    if mode == MOTORS_FLY:
        control_step(est[EST_POS:EST_POS + 3], est[EST_VEL:EST_VEL + 3], est[EST_QUAT:EST_QUAT + 4],
                     est[EST_RATE:EST_RATE + 3], cmd[CMD_POS:CMD_POS + 3], cmd[CMD_VEL:CMD_VEL + 3],
                     cmd[CMD_ACC:CMD_ACC + 3], cmd[CMD_YAW], cmd[CMD_AGE], G, A, M, dt_s, out_rpm, info)
        cmd[CMD_AGE] += dt_s
    elif mode == MOTORS_IDLE:
        for i in range(4):
            out_rpm[i] = cmd[CMD_IDLE_RPM]
    else:
        for i in range(4):
            out_rpm[i] = 0.0


class InnerLoopArrays:
    """The arrays :func:`propagate_imu` and :func:`motor_command` work on, for one autopilot.

    ``estimator`` and ``controller`` stay the owners; this only holds their
    live arrays (taken again by :meth:`refresh` after a gain change) and the
    command array navigation writes.
    """

    def __init__(self, estimator: Estimator, controller: Controller):
        self.estimator = estimator
        self.controller = controller
        self.cmd = np.zeros(CMD_SIZE)
        self.cmd[CMD_IDLE_RPM] = controller.airframe.rotor_min_rpm
        self.rotor_cmd_rpm = np.zeros(4)
        """The last rotor command (written by :func:`motor_command`)."""
        self.refresh()

    def refresh(self) -> None:
        """Take the controller's arrays again (gains are a new array after a change)."""
        self.gains, self.airframe, self.memory, self.info = self.controller.kernel_arrays()

    @property
    def started(self) -> bool:
        """The estimator has started up (before, feed IMU samples with :meth:`start_up_imu`)."""
        return self.estimator.initialized

    def start_up_imu(self, sample: ImuSample) -> None:
        """An IMU sample for the estimator's start-up, which takes them one by one."""
        self.estimator.update_imu(sample)

    def strapdown(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The estimator's (state, ring, gravity, cycle) for :func:`propagate_imu`, once started."""
        return self.estimator.strapdown_arrays()

    def imu_integrated(self, cycle_due: bool) -> None:
        """:func:`propagate_imu` ran; the filter cycle when it said one is due."""
        self.estimator.imu_integrated(cycle_due)

    def set_command(self, motors: float, setpoint: Setpoint | None) -> None:
        """What navigation decided: ``MOTORS_*`` and the setpoint (age 0 from now)."""
        self.refresh()
        c = self.cmd
        if motors == MOTORS_FLY and setpoint is None:
            motors = MOTORS_OFF
        c[CMD_MOTORS] = motors
        if setpoint is not None:
            c[CMD_POS:CMD_POS + 3] = setpoint.position_m
            c[CMD_VEL:CMD_VEL + 3] = setpoint.velocity_mps
            c[CMD_ACC:CMD_ACC + 3] = setpoint.acceleration_mps2
            c[CMD_YAW] = setpoint.yaw_rad
        c[CMD_AGE] = 0.0


__all__ = ["CMD_SIZE", "InnerLoopArrays", "MOTORS_FLY", "MOTORS_IDLE", "MOTORS_OFF", "motor_command",
           "propagate_imu"]
