"""woundsim workers: claim cases from the queue and run them in spawned solver processes."""
