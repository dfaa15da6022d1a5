"""woundsim solver: 3D explicit hexahedral FEM of projectiles penetrating ballistic gelatin.

Pure numpy + numba; never imports the web service. Importing this package (or `solver.scene`,
`solver.reference`, `solver.presets`) does not import numba, so the API process stays light;
the kernels live in `solver.kernels` and are imported only by code that runs the solver.
"""

__version__ = "0.1.0"
