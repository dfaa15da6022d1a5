"""The `woundsim` command line: composes the solver commands (solver.cli) and the service
commands (worker.cli) into one program. Holds no logic of its own."""
