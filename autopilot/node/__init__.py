"""The vehicle's MAVLink node, as tables (see :mod:`autopilot.node.node`).

Modules, one job each: ``node`` (message dispatch, mission storage, notices,
the tick), ``commands`` (a handler per MAV_CMD), ``streams`` (the telemetry
schedule), ``builders`` (the messages), ``guided`` (GUIDED targets -> ENU).
"""

from autopilot.node.builders import CAPABILITIES, GPS_UERE_M, Snapshot, gps_accuracy_m
from autopilot.node.node import NodeConfig, VehicleNode
from autopilot.node.streams import DEFAULT_RATES_HZ

__all__ = ["CAPABILITIES", "DEFAULT_RATES_HZ", "GPS_UERE_M", "NodeConfig", "Snapshot", "VehicleNode",
           "gps_accuracy_m"]
