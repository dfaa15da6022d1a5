"""Helpers of the service tests (settings, clients, workers, waiting); the fixtures are in conftest.py."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
EXECUTOR = "service_executor:run"
PG_URL = os.environ.get("WOUNDSIM_TEST_PG_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test")

TINY_SCENE = {"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
              "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.05}


def fake_estimate(scene) -> dict:
    """The `solver.estimate.estimate_scene` contract, with element counts ∝ block volume / h³."""
    size = {"preview": 1.5, "standard": 0.9, "fine": 0.56, "reference": 0.375}
    b = scene.block
    presets = {}
    for name, h in size.items():
        elements = int(b.length_mm * b.width_mm * b.height_mm / h ** 3)
        steps = int(2000 / h)
        presets[name] = {"elements": elements, "nodes": int(elements * 1.1), "steps": steps,
                         "predicted_wall_s": elements * steps * 2e-8, "element_size_mm": h}
    return {"presets": presets, "chosen": scene.preset, "effects": [{"name": "rigid_projectile", "on": True}],
            "cost_model": {"per_element_cycle_s": 2e-8, "source": "test"}}


def make_settings(tmp_path: Path, db_url: str | None = None, **env):
    from app.settings import Settings
    base = {"WOUNDSIM_EXECUTOR": EXECUTOR, "WOUNDSIM_POLL_S": "0.05", "WOUNDSIM_LEASE_S": "3"}
    if db_url:
        base["DATABASE_URL"] = db_url
    base.update({k: str(v) for k, v in env.items()})
    return Settings.from_env(base, data_dir=tmp_path / "data")


def client_for(settings):
    from fastapi.testclient import TestClient
    from app.main import create_app
    return TestClient(create_app(settings))


def free_port() -> int:
    import socket
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class LiveServer:
    """An app served by a real uvicorn on a free loopback port, in a thread of the test process (so a test can
    still patch the process it runs in). `with LiveServer(app) as srv: httpx.get(srv.base + "/health")`."""

    def __init__(self, app):
        import uvicorn
        self.app = app
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning",
                                                    timeout_graceful_shutdown=2))
        self.thread = threading.Thread(target=self.server.run, name=f"uvicorn-{self.port}", daemon=True)

    def __enter__(self) -> "LiveServer":
        self.thread.start()
        wait_for(lambda: self.server.started or not self.thread.is_alive(), 30, message="uvicorn to start")
        assert self.server.started, "uvicorn did not start"
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(15)


def run_worker_in_thread(settings, processes: int = 1, **kw):
    """A real Worker (spawned solver processes) in a thread of the test; returns (worker, thread)."""
    from worker.main import Worker
    w = Worker(settings, processes, threads=1, **kw)
    t = threading.Thread(target=w.run, daemon=True)
    t.start()
    return w, t


def drain(settings, processes: int = 1, timeout: float = 60.0) -> None:
    """Run a worker until the queue is empty."""
    w, t = run_worker_in_thread(settings, processes, exit_when_idle=True)
    t.join(timeout)
    if t.is_alive():
        w.request_stop()
        w.request_stop()
        t.join(15)
        raise AssertionError(f"the worker did not drain the queue within {timeout} s")


def worker_env(settings, record: Path | None = None, **extra) -> dict:
    env = {**os.environ, "DATABASE_URL": settings.database_url, "WOUNDSIM_DATA_DIR": str(settings.data_dir),
           "WOUNDSIM_EXECUTOR": settings.executor, "WOUNDSIM_LEASE_S": str(settings.lease_s),
           "WOUNDSIM_POLL_S": str(settings.poll_s), "WOUNDSIM_MAX_ATTEMPTS": str(settings.max_attempts),
           "WOUNDSIM_THREADS": "1", "WOUNDSIM_LOG_LEVEL": "WARNING"}
    if record is not None:
        env["WOUNDSIM_TEST_RECORD"] = str(record)
    env.update({k: str(v) for k, v in extra.items()})
    return env


class WorkerProcs:
    """`woundsim-worker` subprocesses (python -m worker), killed at teardown if still running."""

    def __init__(self):
        self.procs: list[subprocess.Popen] = []

    def start(self, env: dict, *args: str, log: Path | None = None, module: str = "worker") -> subprocess.Popen:
        out = open(log, "ab") if log else subprocess.DEVNULL
        p = subprocess.Popen([sys.executable, "-m", module, *args], env=env, cwd=REPO,
                             stdout=out, stderr=subprocess.STDOUT)
        self.procs.append(p)
        return p

    def stop_all(self, timeout: float = 30.0) -> list[int | None]:
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        codes = []
        deadline = time.monotonic() + timeout
        for p in self.procs:
            try:
                codes.append(p.wait(max(0.1, deadline - time.monotonic())))
            except subprocess.TimeoutExpired:
                p.kill()
                codes.append(p.wait())
        return codes

    def kill_all(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def wait_for(predicate, timeout: float, interval: float = 0.05, message: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {message}")


# `python -m worker.cli`, standing in for solver.estimate with its contract should it not import
SERVE = """
import sys
try:
    import solver.estimate
except ImportError:
    import app.estimates, service_helpers
    app.estimates.estimate = service_helpers.fake_estimate
from worker.cli import main
sys.exit(main(sys.argv[1:]))
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
