"""Motion: tracks, interpolation functions, and (later) the event list and controllers."""
