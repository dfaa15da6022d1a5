"""Post-processing of woundsim results: pure numpy, SI units in and out.

One measurement per module, each with a docstring that says exactly what it measures:

* `trajectory`     — depth, speed, yaw, neck length, exit / stopping (seed paper Fig. 5)
* `channel`        — permanent channel (eroded gelatin) and temporary cavity radius vs depth
* `stressed_zone`  — diameter of the gelatin above a von Mises threshold (seed paper Fig. 6)
* `energy_deposit` — energy deposited per unit depth dE/dx
* `geometry`       — shared mesh helpers (centroids, volumes, model symmetry)
"""
