"""A real woundsim service for the browser tests: the API (app.main.create_app under uvicorn, in a thread)
and a real worker (worker.main.Worker, spawned solver processes) on a temporary data folder.

`executor` picks what the solver processes run: "synthetic" = tests/browser/synthetic_case.py (the
solver's own .vtp/plot writers on an analytic case), "real" = solver.run:run_case. With "synthetic" the
cost estimate comes from synthetic_case.estimate_scene as well (patched into app.estimates).

Run it by hand to look at the pages:  .venv/bin/python tests/browser/webservice.py [--port 8765] [--real]
"""
from __future__ import annotations

import os
import socket
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def real_solver_missing() -> str | None:
    """Why the real solver cannot run a case yet (None when it can)."""
    import importlib
    for module, attr in (("solver.run", "run_case"), ("solver.estimate", "estimate_scene")):
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            return f"{module} is not importable yet ({exc})"
        if not hasattr(mod, attr):
            return f"{module}.{attr} does not exist yet"
    return None


@contextmanager
def live_service(data_dir: Path, executor: str = "synthetic", port: int | None = None, processes: int = 2):
    import uvicorn

    from app import estimates
    from app.main import create_app
    from app.settings import Settings
    from worker.main import Worker

    port = port or free_port()
    spec = "synthetic_case:run_case" if executor == "synthetic" else "solver.run:run_case"
    # spawned solver processes import the executor by name: put tests/browser on their path
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(HERE), str(REPO), os.environ.get("PYTHONPATH")) if p)
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    settings = Settings.from_env({"WOUNDSIM_EXECUTOR": spec, "WOUNDSIM_POLL_S": "0.1", "WOUNDSIM_LEASE_S": "5"},
                                 data_dir=data_dir)
    original = estimates.estimate
    if executor == "synthetic":
        import synthetic_case
        estimates.estimate = synthetic_case.estimate_scene
    app = create_app(settings)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning",
                                           timeout_graceful_shutdown=1))
    api = threading.Thread(target=server.run, daemon=True, name="uvicorn")
    api.start()
    worker = Worker(settings, processes, threads=1, grace_s=1.0)
    wt = threading.Thread(target=worker.run, daemon=True, name="worker")
    wt.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if time.monotonic() > deadline:
            raise RuntimeError("the API did not start")
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        worker.request_stop()
        worker.request_stop()
        server.should_exit = True
        api.join(10)
        wt.join(20)
        estimates.estimate = original


if __name__ == "__main__":
    import argparse
    import tempfile

    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=8765)
    ap.add_argument("--real", action="store_true")
    ap.add_argument("--data-dir", default=None)
    a = ap.parse_args()
    data = Path(a.data_dir or tempfile.mkdtemp(prefix="woundsim-web-"))
    with live_service(data, "real" if a.real else "synthetic", a.port) as url:
        print(f"serving {url} (data in {data})", flush=True)
        try:
            while True:
                time.sleep(1)
        except KeyboardInterrupt:
            pass
