"""Load benchmark of the service (issue #8): status and results reads under load while two workers compute.

    .venv/bin/python benchmarks/service_load.py [--rate 200] [--duration 10] [--clients 8] [--workers 2]
        [--executor solver.run:run_case] [--api-processes N] [--running-only]

It starts the API (`python -m worker.cli serve --workers 0`, SQLite in a fresh temporary data folder unless
DATABASE_URL is set) and `--workers` worker processes (`python -m worker`, one solver process each), runs a
few short cases to completion (so results reads return a real result with its file list), then queues one
long case per worker so that every worker is running a case for the whole measurement. A second process then
sends GET /jobs/{id} (of the finished and of the running cases) and GET /jobs/{id}/results (of the finished
ones), alternately, over loopback, open loop at `--rate` requests a second for `--duration` seconds from
`--clients` keep-alive connections, and reports the achieved rate and the latency percentiles, per kind of
read too: printed, then as one JSON line (the last line of the output). A finished case's answers come from
the API's memory after the first read (app/finished.py); `--running-only` reads only the running cases'
status, each a database read, the worst case. It also reports the share of a core that the API and the
workers (with their solvers) used during the load, and the API's CPU time per request.

The cases run the service tests' synthetic executor (tests/service/service_executor.py: the solver's
interface, progress once per chunk, real result files, but it sleeps instead of computing), so the numbers
measure the API and the job store under the workers' progress writes, not CPU contention with a solver.
`--executor solver.run:run_case` runs the real solver instead (CPU heavy: it competes with the API).

Latency is from the moment a request is sent to its full response; `p99_from_schedule_ms` counts from the
moment the open-loop schedule meant to send it, so a client that falls behind shows up there.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import math
import multiprocessing as mp
import os
import platform
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parent.parent
TESTS = REPO / "tests" / "service"
SCENE = {"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
         "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.05}
# the cases that keep the workers busy during the measurement: with the real solver the BB
# calibration shot at `preview` (quarter model, ~22 000 elements, about a minute at 1 thread);
# the synthetic executor ignores the scene and follows the title's instructions
RUNNING_SCENE = {"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
                 "block": {"length_mm": 150, "width_mm": 80, "height_mm": 80}}

sys.path.insert(0, str(TESTS))
from service_helpers import SERVE, free_port, wait_for as _wait_for  # noqa: E402  (shared with the tests)


def wait_for(predicate, timeout: float, what: str, interval: float = 0.1):
    return _wait_for(predicate, timeout, interval=interval, message=what)


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile (q in 0–100) of a non-empty list."""
    ordered = sorted(values)
    rank = max(1, math.ceil(q / 100 * len(ordered)))
    return ordered[rank - 1]


# ---- the load generator (a second process) -------------------------------------------------------

def generate(base: str, paths: list[tuple[str, str]], rate: float, duration: float, clients: int, out) -> None:
    """Open loop: request i is due at t0 + i/rate; `clients` keep-alive connections on one asyncio loop.

    A minimal HTTP/1.1 client (GET, Content-Length bodies) instead of httpx: the generator shares the
    machine's cores with the API and the solvers, so its own cost per request must stay small, and a
    single-threaded loop does not queue responses behind its own threads' GIL waits (httpx in 8 threads
    used ~30 % of a core at 200 req/s and added its own waits to the latencies it measured)."""
    asyncio.run(_generate(base, paths, rate, duration, clients, out))


async def _generate(base, paths, rate, duration, clients, out) -> None:
    host, port = base.split("://", 1)[1].rsplit(":", 1)
    total = int(rate * duration)
    records: list[tuple[str, int, float, float, float]] = []    # kind, status, due, sent, done
    state = {"next": 0}

    async def get(reader, writer, path: str) -> int:
        writer.write(f"GET {path} HTTP/1.1\r\nHost: {host}\r\nAccept: application/json\r\n\r\n".encode())
        head = await reader.readuntil(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        headers = dict(line.split(":", 1) for line in lines[1:] if ":" in line)
        length = {k.strip().lower(): v.strip() for k, v in headers.items()}.get("content-length")
        if length is None:
            raise RuntimeError(f"service_load: a response without Content-Length to GET {path}: {lines[0]}")
        await reader.readexactly(int(length))
        return int(lines[0].split()[1])

    async def client(t0: float):
        reader, writer = await asyncio.open_connection(host, int(port))
        await get(reader, writer, "/health")                    # open the connection before the clock starts
        try:
            while (i := state["next"]) < total:
                state["next"] += 1
                due = t0 + i / rate
                delay = due - time.perf_counter()
                if delay > 0:
                    await asyncio.sleep(delay)
                kind, path = paths[i % len(paths)]
                sent = time.perf_counter()
                try:
                    status = await get(reader, writer, path)
                except (OSError, asyncio.IncompleteReadError):
                    status = -1
                    writer.close()
                    reader, writer = await asyncio.open_connection(host, int(port))
                records.append((kind, status, due, sent, time.perf_counter()))
        finally:
            writer.close()

    t0 = time.perf_counter() + 0.5
    await asyncio.gather(*(client(t0) for _ in range(clients)))
    out.put({"t0": t0, "records": records})


# ---- the service -----------------------------------------------------------------------------------

class Service:
    def __init__(self, data_dir: Path, workers: int, executor: str, api_processes: int | None = None):
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.env = {**os.environ,
                    "PYTHONPATH": os.pathsep.join(p for p in (str(REPO), str(TESTS), os.environ.get("PYTHONPATH"))
                                                  if p),
                    "WOUNDSIM_DATA_DIR": str(data_dir), "WOUNDSIM_EXECUTOR": executor, "WOUNDSIM_THREADS": "1",
                    "WOUNDSIM_POLL_S": "0.2", "WOUNDSIM_LOG_LEVEL": "WARNING"}
        if "DATABASE_URL" not in os.environ:
            self.env["DATABASE_URL"] = f"sqlite:///{data_dir / 'woundsim.db'}"
        self.log = open(data_dir / "service.log", "ab")
        self.api = subprocess.Popen([sys.executable, "-c", SERVE, "serve", "--port", str(self.port), "--workers", "0",
                                     "--data-dir", str(data_dir), "--log-level", "warning",
                                     *(["--api-processes", str(api_processes)] if api_processes else [])],
                                    env=self.env, cwd=REPO, stdout=self.log, stderr=subprocess.STDOUT)
        wait_for(self._up, 60, "the API")
        self.workers = [subprocess.Popen([sys.executable, "-m", "worker", "--processes", "1", "--grace-s", "1"],
                                         env=self.env, cwd=REPO, stdout=self.log, stderr=subprocess.STDOUT)
                        for _ in range(workers)]

    def _up(self) -> bool:
        if self.api.poll() is not None:
            raise SystemExit(f"service_load: the API exited with {self.api.returncode}; see {self.log.name}")
        try:
            return httpx.get(self.base + "/health", timeout=2).status_code == 200
        except httpx.HTTPError:
            return False

    def submit(self, title: str, scene: dict = SCENE) -> str:
        r = httpx.post(self.base + "/processes/penetration/execution", json={"inputs": {**scene, "title": title}},
                       timeout=30)
        r.raise_for_status()
        return r.json()["jobID"]

    def status(self, jid: str) -> dict:
        return httpx.get(f"{self.base}/jobs/{jid}", timeout=10).json()

    def stop(self) -> None:
        for p in self.workers:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        if self.api.poll() is None:
            self.api.send_signal(signal.SIGINT)
        for p in [*self.workers, self.api]:
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.log.close()


def _process_tree(pid: int) -> list[int]:
    """pid and all its descendants (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    tree, todo = [], [pid]
    while todo:
        p = todo.pop()
        tree.append(p)
        todo.extend(children.get(p, []))
    return tree


def cpu_seconds(groups: dict[str, list[int]]) -> dict[str, float]:
    """CPU time (user + system, s) used so far by each group of processes and their descendants; {} off Linux.

    A process that ended between two readings drops out of the second, so compare over a window in which
    the service's processes all live (the measurement)."""
    if not os.path.isdir("/proc"):
        return {}
    tick = os.sysconf("SC_CLK_TCK")
    used = {}
    for name, pids in groups.items():
        total = 0
        for pid in (p for root in pids for p in _process_tree(root)):
            try:
                with open(f"/proc/{pid}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
                total += int(fields[11]) + int(fields[12])        # utime, stime
            except (OSError, ValueError, IndexError):
                pass
        used[name] = total / tick
    return used


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            model = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} CPUs, Python {platform.python_version()}, {platform.system()}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rate", type=float, default=200.0, help="target requests per second (default 200)")
    p.add_argument("--duration", type=float, default=10.0, help="seconds of load (default 10)")
    p.add_argument("--clients", type=int, default=8, help="concurrent keep-alive connections (default 8)")
    p.add_argument("--workers", type=int, default=2, help="worker processes computing during the load (default 2)")
    p.add_argument("--api-processes", type=int, default=None,
                   help="API server processes (`woundsim serve --api-processes`; default: serve's own default)")
    p.add_argument("--running-only", action="store_true",
                   help="read only the status of the running cases (never answered from memory: app/finished.py) "
                        "instead of the mix of finished and running status and finished results")
    p.add_argument("--finished", type=int, default=4, help="short cases run first, whose results are read")
    p.add_argument("--executor", default="service_executor:run",
                   help="WOUNDSIM_EXECUTOR of the workers (default: the tests' synthetic executor)")
    p.add_argument("--keep", action="store_true", help="keep the temporary data folder (its service.log)")
    args = p.parse_args(argv)
    if args.finished < 1 or args.workers < 0 or args.rate <= 0 or args.duration <= 0 or args.clients < 1:
        p.error("--finished, --clients ≥ 1; --rate, --duration > 0")

    load_before = [round(x, 2) for x in os.getloadavg()]
    data_dir = Path(tempfile.mkdtemp(prefix="woundsim-load-"))
    service = Service(data_dir, args.workers, args.executor, args.api_processes)
    try:
        wait_for(lambda: len(httpx.get(service.base + "/health").json()["workers"]) >= args.workers, 60,
                 "the workers to register")
        finished = [service.submit(f"chunks=2 dt=0.05 finished {i}") for i in range(args.finished)]
        wait_for(lambda: all(service.status(j)["status"] == "successful" for j in finished), 120,
                 "the short cases to finish")
        chunks = math.ceil((args.duration + 30) / 0.5)          # outlasts the measurement
        running = [service.submit(f"chunks={chunks} dt=0.5 running {i}", RUNNING_SCENE) for i in range(args.workers)]
        wait_for(lambda: all(service.status(j)["status"] == "running" for j in running), 60,
                 "a case running on every worker")
        if args.running_only:
            paths = [("status running", f"/jobs/{j}") for j in running]
        else:
            status_paths = [("status finished", f"/jobs/{j}") for j in finished] + \
                           [("status running", f"/jobs/{j}") for j in running]
            paths = [pair for i, status in enumerate(status_paths)
                     for pair in (status, ("results", f"/jobs/{finished[i % len(finished)]}/results"))]
        ctx = mp.get_context("spawn")
        out = ctx.Queue()
        gen = ctx.Process(target=generate, args=(service.base, paths, args.rate, args.duration, args.clients, out))
        groups = {"api": [service.api.pid], "workers and solvers": [w.pid for w in service.workers]}
        cpu_before, wall_before = cpu_seconds(groups), time.perf_counter()
        gen.start()
        got = out.get(timeout=args.duration + 120)
        cpu_after, wall = cpu_seconds(groups), time.perf_counter() - wall_before
        gen.join(30)
        still_running = sum(service.status(j)["status"] == "running" for j in running)
        progress = [service.status(j)["progress"] for j in running]
        for jid in running:
            httpx.delete(f"{service.base}/jobs/{jid}", timeout=10)
    finally:
        service.stop()

    records = got["records"]
    lat = [(done - sent) * 1e3 for _, _, _, sent, done in records]
    lat_sched = [(done - due) * 1e3 for _, _, due, _, done in records]
    span = max(done for *_, done in records) - got["t0"]
    statuses: dict[str, int] = {}
    for kind, status, *_ in records:
        statuses[f"{kind} {status}"] = statuses.get(f"{kind} {status}", 0) + 1
    by_kind = {}
    for kind in sorted({kind for kind, *_ in records}):
        k = [(done - sent) * 1e3 for kk, _, _, sent, done in records if kk == kind]
        by_kind[kind] = {"n": len(k), "p50_ms": round(percentile(k, 50), 2), "p99_ms": round(percentile(k, 99), 2)}
    errors = sum(1 for _, status, *_ in records if status != 200)
    summary = {
        "target_rps": args.rate, "duration_s": args.duration, "clients": args.clients, "requests": len(records),
        "achieved_rps": round(len(records) / span, 1), "p50_ms": round(percentile(lat, 50), 2),
        "p99_ms": round(percentile(lat, 99), 2), "max_ms": round(max(lat), 2),
        "p99_from_schedule_ms": round(percentile(lat_sched, 99), 2), "non_200": errors, "by_kind": by_kind,
        "statuses": statuses, "running_only": args.running_only, "workers": args.workers,
        "api_processes": args.api_processes or "serve default",
        "workers_running_at_end": still_running,
        "running_progress_after": progress, "executor": args.executor,
        "database": "sqlite" if "DATABASE_URL" not in os.environ else "DATABASE_URL", "machine": machine(),
        "loadavg_before": load_before,
        # share of one core each group used during the measurement, and the API's CPU per request
        "cpu_cores_used": {k: round((cpu_after[k] - cpu_before[k]) / wall, 2) for k in cpu_before},
        "api_cpu_ms_per_request": (round((cpu_after["api"] - cpu_before["api"]) * 1e3 / len(records), 2)
                                   if cpu_before else None),
    }
    print(f"machine: {summary['machine']}; load average before the run {load_before}")
    print(f"{len(records)} requests in {span:.2f} s: {summary['achieved_rps']} req/s (target {args.rate:g}), "
          f"{errors} not 200; {still_running}/{args.workers} workers still running a case at the end "
          f"(progress {progress})")
    print(f"latency ms: p50 {summary['p50_ms']}  p99 {summary['p99_ms']}  max {summary['max_ms']}  "
          f"(p99 from schedule {summary['p99_from_schedule_ms']})")
    if summary["cpu_cores_used"]:
        print(f"cores used during the load: {summary['cpu_cores_used']} (the generator: the rest); "
              f"API CPU {summary['api_cpu_ms_per_request']} ms per request")
    for kind, v in by_kind.items():
        print(f"  {kind:16s} n={v['n']}  p50 {v['p50_ms']}  p99 {v['p99_ms']}")
    print(json.dumps(summary))
    if args.keep:
        print(f"data folder kept: {data_dir}", file=sys.stderr)
    else:
        shutil.rmtree(data_dir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
