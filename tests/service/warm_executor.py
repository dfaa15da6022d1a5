"""service_executor.run with a module `preload()`, as solver.run has: it appends a "preload" line (pid, time)
to $WOUNDSIM_TEST_RECORD and takes PRELOAD_S, standing in for the 2.5 s of libraries a real solver process
loads before its case (worker.runner)."""
from __future__ import annotations

import json
import os
import time

from service_executor import run  # noqa: F401  (the executor: "warm_executor:run")

PRELOAD_S = 0.5


def preload() -> float:
    time.sleep(PRELOAD_S)
    path = os.environ.get("WOUNDSIM_TEST_RECORD")
    if path:
        line = json.dumps({"event": "preload", "pid": os.getpid(), "t": time.time()}) + "\n"
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line.encode())
        finally:
            os.close(fd)
    return PRELOAD_S
