"""Errors the solver raises, split the way a job service needs them.

`CaseError`: the case itself cannot be simulated or went wrong numerically (bad input, a mesh
too large, the watchdog stopped a diverging run). The job is marked failed with failure_kind
"case" and the message is shown to the user as is; retrying the same scene will not help.
`Cancelled`: the run was stopped on request between chunks of time steps.
Anything else escaping the solver is a system failure (a bug, memory, disk).
"""


class CaseError(Exception):
    """The scene cannot be simulated, or the run was stopped by the watchdog; say why and where."""


class Cancelled(Exception):
    """The run was cancelled through the should_cancel hook."""
