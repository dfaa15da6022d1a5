"""End to end over real HTTP: `woundsim serve` (API + a local worker process), a case submitted, followed by
server-sent events, its results and files downloaded; restarts; the real solver when it exists."""
from __future__ import annotations

import http.client
import json
import os
import signal
import subprocess
import sys

import httpx
import pytest

from service_helpers import REPO, SERVE, TINY_SCENE, WorkerProcs, free_port, make_settings, wait_for, worker_env


class Server:
    def __init__(self, tmp_path, env: dict, workers: int, port: int | None = None, api_processes: int | None = None):
        self.port = port or free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = tmp_path / f"serve-{self.port}.log"
        self.proc = subprocess.Popen(
            [sys.executable, "-c", SERVE, "serve", "--port", str(self.port), "--workers", str(workers),
             "--data-dir", str(tmp_path / "data"), "--log-level", "warning",
             *(["--api-processes", str(api_processes)] if api_processes else [])],
            env=env, cwd=REPO, stdout=open(self.log, "ab"), stderr=subprocess.STDOUT)
        wait_for(self._up, 60, interval=0.2, message=f"the API on port {self.port} ({self.log})")

    def _up(self) -> bool:
        if self.proc.poll() is not None:
            raise AssertionError(f"serve exited with {self.proc.returncode}: {self.log.read_text()[-3000:]}")
        try:
            return httpx.get(self.base + "/health", timeout=2).status_code == 200
        except httpx.HTTPError:
            return False

    def stop(self, sig=signal.SIGINT, timeout=40) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError(f"serve did not stop within {timeout} s: {self.log.read_text()[-3000:]}")


def read_events(url: str, timeout: float = 120) -> list[dict]:
    events, ev = [], {}
    with httpx.stream("GET", url, timeout=httpx.Timeout(timeout, read=30)) as s:
        assert s.status_code == 200 and s.headers["content-type"].startswith("text/event-stream")
        for line in s.iter_lines():
            if line.startswith("data:"):
                ev["data"] = json.loads(line[5:])
            elif line.startswith("id:"):
                ev["id"] = int(line[3:])
            elif line == "" and ev:
                events.append(ev)
                ev = {}
    return events


def raw_get(port: int, path: str) -> int:
    """A request whose path is sent exactly as written (no client-side '..' normalisation)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    conn.putrequest("GET", path, skip_host=False, skip_accept_encoding=True)
    conn.endheaders()
    status = conn.getresponse().status
    conn.close()
    return status


def _env(tmp_path, **extra) -> dict:
    env = worker_env(make_settings(tmp_path), **extra)
    env.pop("DATABASE_URL")                   # serve's own default: SQLite under --data-dir
    return env


def submit_and_follow(base: str, scene: dict, timeout: float = 120) -> tuple[str, list[dict]]:
    r = httpx.post(base + "/processes/penetration/execution", json={"inputs": scene},
                   headers={"Idempotency-Key": "e2e-1"}, timeout=30)
    assert r.status_code == 201, r.text
    assert r.headers["location"] == f"/jobs/{r.json()['jobID']}"
    return r.json()["jobID"], read_events(base + r.headers["location"] + "/events", timeout)


def check_results_served(base: str, jid: str, port: int) -> dict:
    res = httpx.get(f"{base}/jobs/{jid}/results", timeout=30)
    assert res.status_code == 200, res.text
    body = res.json()
    names = {f["name"]: f for f in body["files"]}
    assert "summary.json" in names and any(n.endswith(".vtkhdf") for n in names)
    for f in body["files"]:
        got = httpx.get(base + f["href"], timeout=60)
        assert got.status_code == 200 and got.headers["content-type"].split(";")[0] == f["type"]
        assert len(got.content) == f["size"]
    for path in (f"/jobs/{jid}/files/../../woundsim.db", f"/jobs/{jid}/files/web/../../../woundsim.db",
                 f"/jobs/{jid}/files/%2e%2e/%2e%2e/woundsim.db", f"/jobs/{jid}/files/..%2F..%2Fwoundsim.db",
                 f"/jobs/{jid}/files//etc/passwd", f"/jobs/{jid}/files/./summary.json"):
        assert raw_get(port, path) == 404, path
    return body


def test_serve_runs_a_case_submitted_over_http(tmp_path):
    server = Server(tmp_path, _env(tmp_path), workers=1)
    try:
        health = wait_for(lambda: (h := httpx.get(server.base + "/health").json())["workers"] and h, 30,
                          message="the local worker to register")
        assert health["workers"][0]["processes"] == 1
        bullets = httpx.get(server.base + "/bullets").json()["bullets"]
        assert "bb-4.5" in {b["id"] for b in bullets}
        jid, events = submit_and_follow(server.base, {**TINY_SCENE, "title": "chunks=6 dt=0.3"})
        statuses = [e["data"]["status"] for e in events]
        assert statuses[0] in ("accepted", "running") and statuses[-1] == "successful" and "running" in statuses
        progress = [e["data"]["progress"] for e in events if e["data"]["status"] == "running"]
        assert progress == sorted(progress) and max(progress) > 0
        check_results_served(server.base, jid, server.port)
        # the retried submission (same Idempotency-Key) is the same job, even after it finished
        again = httpx.post(server.base + "/processes/penetration/execution",
                           json={"inputs": {**TINY_SCENE, "title": "chunks=6 dt=0.3"}},
                           headers={"Idempotency-Key": "e2e-1"})
        assert again.status_code == 201 and again.json()["jobID"] == jid
    finally:
        code = server.stop(signal.SIGINT)
    assert code == 0
    assert "Traceback" not in server.log.read_text()


def test_serve_refuses_a_public_address_without_tokens(tmp_path):
    r = subprocess.run([sys.executable, "-m", "worker.cli", "serve", "--host", "0.0.0.0", "--data-dir",
                        str(tmp_path)], env=_env(tmp_path), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "WOUNDSIM_TOKENS" in r.stderr
    assert not (tmp_path / "woundsim.db").exists()


def _spawned_children(pid: int) -> list[int]:
    """Child processes of pid started by multiprocessing's spawn (uvicorn's server processes)."""
    found = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/stat") as fh:
                ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as fh:
                cmdline = fh.read()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == pid and b"spawn_main" in cmdline:
            found.append(int(entry))
    return found


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="counts processes through /proc")
def test_serve_with_two_api_processes_answers_and_stops_them_all(tmp_path):
    server = Server(tmp_path, _env(tmp_path), workers=0, api_processes=2)
    try:
        children = wait_for(lambda: len(c := _spawned_children(server.proc.pid)) == 2 and c, 30,
                            message="two API server processes")
        ids = [httpx.post(server.base + "/processes/penetration/execution",
                          json={"inputs": {**TINY_SCENE, "title": f"t{i}"}}).json()["jobID"] for i in range(6)]
        # a new connection each: they land on either process, and each sees every job
        assert all(httpx.get(f"{server.base}/jobs/{j}").json()["status"] == "accepted" for j in ids * 5)
        assert httpx.get(server.base + "/jobs").json()["numberMatched"] == 6
    finally:
        assert server.stop() == 0
    assert not any(os.path.exists(f"/proc/{c}") for c in children)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_serve_killed_outright_takes_its_api_processes_with_it(tmp_path):
    server = Server(tmp_path, _env(tmp_path), workers=0, api_processes=2)
    children = wait_for(lambda: len(c := _spawned_children(server.proc.pid)) == 2 and c, 30,
                        message="two API server processes")
    server.stop(signal.SIGKILL)
    wait_for(lambda: not any(os.path.exists(f"/proc/{c}") for c in children), 20,
             message=f"the API server processes {children} to end after serve was killed")
    with pytest.raises(httpx.HTTPError):                 # nobody is left serving the port
        httpx.get(server.base + "/health", timeout=2)


def test_serve_refuses_fewer_than_one_api_process(tmp_path):
    r = subprocess.run([sys.executable, "-m", "worker.cli", "serve", "--api-processes", "0", "--data-dir",
                        str(tmp_path)], env=_env(tmp_path), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--api-processes must be at least 1" in r.stderr


def test_api_restart_while_a_case_runs_loses_nothing(tmp_path):
    env = _env(tmp_path)
    env["DATABASE_URL"] = make_settings(tmp_path).database_url
    workers = WorkerProcs()
    w = workers.start(env, "--processes", "1", log=tmp_path / "worker.log")
    try:
        api = Server(tmp_path, env, workers=0)
        r = httpx.post(api.base + "/processes/penetration/execution",
                       json={"inputs": {**TINY_SCENE, "title": "chunks=20 dt=0.2"}})
        jid = r.json()["jobID"]
        wait_for(lambda: httpx.get(f"{api.base}/jobs/{jid}").json()["progress"] > 0, 60, message="the case to run")
        api.stop(signal.SIGKILL)
        api2 = Server(tmp_path, env, workers=0, port=api.port)
        try:
            events = read_events(f"{api2.base}/jobs/{jid}/events")
            assert events[-1]["data"]["status"] == "successful" and events[-1]["data"]["attempts"] == 1
            assert httpx.get(f"{api2.base}/jobs/{jid}/results").status_code == 200
        finally:
            api2.stop()
    finally:
        assert workers.stop_all() == [0]
    assert w.returncode == 0


@pytest.mark.e2e_solver
def test_real_solver_end_to_end(tmp_path):
    try:
        import solver.run  # noqa: F401  (only: can it be imported)
    except ImportError as exc:
        pytest.skip(f"solver.run cannot be imported yet ({exc}); this test runs the real solver through the service")
    env = _env(tmp_path)
    env.pop("WOUNDSIM_EXECUTOR")              # the default: solver.run:run_case
    env["WOUNDSIM_THREADS"] = str(min(2, os.cpu_count() or 1))
    server = Server(tmp_path, env, workers=1)
    try:
        est = httpx.post(server.base + "/estimates", json=TINY_SCENE, timeout=60)
        assert est.status_code == 200 and est.json()["chosen"] == "preview"
        jid, events = submit_and_follow(server.base, TINY_SCENE, timeout=900)
        last = events[-1]["data"]
        assert last["status"] == "successful", last
        body = check_results_served(server.base, jid, server.port)
        assert body["headline"] and body["histories"]
        roles = {f["role"] for f in body["files"]}
        assert {"result", "summary", "manifest", "surface", "plot"} <= roles
        types = {f["type"] for f in body["files"]}
        assert {"application/x-hdf5", "image/png", "image/svg+xml"} <= types
    finally:
        server.stop()
