"""Flying over MAVLink: the ground station link to one vehicle, the sitl launcher."""
