"""Planning: waypoint times from limits, and the whole pipeline from waypoints to control-rate samples."""
