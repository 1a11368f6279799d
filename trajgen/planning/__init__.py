"""Planning: timing from limits (the time-optimal speed profile, a C² time law shaped after it, the motion
along the geometric path) and the whole pipeline from waypoints to control-rate samples."""
