"""What an ArduCopter does in its first seconds, for the sitl's ArduPilot fidelity mode.

Measured on ArduCopter 4.5.5 SITL (``../shared/arducopter``, ``--model +``,
copter.parm) and read in its source (the ``14y0/ardupilot-4.5.5`` snapshot of
upstream commit 142aece2). Each behaviour names the function it copies:

* **The mission store is not ready at first.** The vehicle answers MAVLink
  while ``Copter::init_ardupilot`` (ArduCopter/system.cpp) is still running;
  until ``mission.init()`` has run, ``AP_Mission::num_commands_max()`` is 0 and
  ``MissionItemProtocol::handle_mission_count``
  (libraries/GCS_MAVLink/MissionItemProtocol.cpp) answers every MISSION_COUNT
  with MAV_MISSION_NO_SPACE and "Only 0 items are supported": about 1.2 s
  (:attr:`ArduCopterBoot.mission_store_ready_s`).
* **No position for a while.** EKF3 fuses GPS only some time after boot
  ("EKF3 IMU0 is using GPS" ~41 s after boot on ArduCopter SITL); before that
  ``Copter::ekf_has_absolute_position`` (ArduCopter/system.cpp) is false, its
  EKF_STATUS_REPORT flags are 167 (attitude, velocities, vertical position,
  CONST_POS_MODE) and afterwards 831 (+ horizontal position, relative and
  absolute, and their predictions, no CONST_POS_MODE). Here that takes
  :attr:`ArduCopterBoot.position_after_s` of simulated time: a few seconds,
  not 41, so tests stay short; the order of events is ArduCopter's.
* **Modes that need a position are refused without one once armed**
  (``Copter::set_mode``, ArduCopter/mode.cpp: "Mode change to AUTO failed:
  requires position", for every mode whose ``requires_GPS()`` is true;
  disarmed, any mode is accepted: ``ignore_checks = !motors->armed()``), and
  arming in them fails its pre-arm check ("PreArm: Need Position Estimate",
  ``AP_Arming_Copter::mandatory_gps_checks``). STABILIZE skips those checks
  (``AP_Arming_Copter::gps_checks`` returns early when the mode does not
  require GPS): it arms without a position, and then AUTO is refused.
* **GLOBAL_POSITION_INT at lat/lon 0 before the fix**: it is streamed from
  boot, with the zeros ``AP_AHRS::get_location`` leaves when it has no
  position (``GCS_MAVLINK::send_global_position_int``,
  libraries/GCS_MAVLink/GCS_Common.cpp).
* **No home before the EKF origin**: HOME_POSITION is sent only once home is
  set (``GCS_MAVLINK::send_home_position`` returns when ``!AP::ahrs().home_is_set()``).

Pure data and functions; the commander, executor and node ask them.
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

M = mavlink

EKF_FLAGS_NO_POSITION = (M.EKF_ATTITUDE | M.EKF_VELOCITY_HORIZ | M.EKF_VELOCITY_VERT | M.EKF_POS_VERT_ABS
                         | M.EKF_CONST_POS_MODE)
"""167: what ArduCopter SITL's EKF_STATUS_REPORT says before it uses GPS (measured)."""
EKF_FLAGS_POSITION = (M.EKF_ATTITUDE | M.EKF_VELOCITY_HORIZ | M.EKF_VELOCITY_VERT | M.EKF_POS_HORIZ_REL
                      | M.EKF_POS_HORIZ_ABS | M.EKF_POS_VERT_ABS | M.EKF_PRED_POS_HORIZ_REL
                      | M.EKF_PRED_POS_HORIZ_ABS)
"""831: and once it does (measured)."""

MODES_REQUIRING_POSITION = frozenset({3, 4, 5, 6, 17})
"""AUTO, GUIDED, LOITER, RTL, BRAKE: the modes of this vehicle whose ``requires_GPS()`` is true
(``ModeAuto``, ``ModeGuided``, ``ModeLoiter``, ``ModeRTL``, ``ModeBrake`` in ArduCopter/mode.h);
STABILIZE (0) and LAND (9) are flown without one."""


@dataclass(frozen=True)
class ArduCopterBoot:
    """ArduCopter's boot timeline in simulated seconds since boot (see the module docstring)."""

    mission_store_ready_s: float = 1.2
    """MISSION_COUNT answered NO_SPACE before this (``mission.init()`` in ``Copter::init_ardupilot``)."""
    position_after_s: float = 5.0
    """The EKF has an absolute position from here on (ArduCopter SITL: ~41 s; shortened)."""

    def mission_store_ready(self, since_boot_s: float) -> bool:
        return since_boot_s >= self.mission_store_ready_s

    def has_position(self, since_boot_s: float, estimate_ok: bool) -> bool:
        """``Copter::ekf_has_absolute_position``: the boot delay passed and the estimator has a fix."""
        return estimate_ok and since_boot_s >= self.position_after_s

    @staticmethod
    def ekf_flags(has_position: bool) -> int:
        return EKF_FLAGS_POSITION if has_position else EKF_FLAGS_NO_POSITION

    @staticmethod
    def mode_requires_position(custom_mode: int) -> bool:
        return custom_mode in MODES_REQUIRING_POSITION
