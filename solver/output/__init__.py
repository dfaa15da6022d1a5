"""Result output: the per-case VTKHDF file (`vtkhdf`) and the browser PolyData files (`vtp`, `faces`)."""
from solver.output.vtkhdf import ResultWriter, read_mesh, read_result, read_snapshot  # noqa: F401
