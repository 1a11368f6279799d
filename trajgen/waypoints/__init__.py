"""The waypoints stage: a waypoint file (YAML) read and checked into :class:`Waypoints`, planned with
:func:`trajgen.plan` (:mod:`trajgen.waypoints.waypoint_file`)."""
