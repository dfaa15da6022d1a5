"""Eroding penalty contact between the projectile and the gelatin: pre-built faces switched on by
erosion (faces.py), bucket grids (grid.py), node-to-segment penalty forces (penalty.py) and the
per-cycle pass (step.py)."""
