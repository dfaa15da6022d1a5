"""A cheap stand-in for solver.run.run_case (same signature), for the queue and worker tests.

It does real work in chunks: sleeps, reports progress, honours should_cancel, and writes the files a
real run writes (summary.json, result.vtkhdf, web/manifest.json + a .vtp, plots/*.png|svg). Every
start and completion is appended to $WOUNDSIM_TEST_RECORD (one JSON line, O_APPEND), so a test can
check that no case ran twice.

The scene's `title` steers it: `"chunks=5 dt=0.1 fail=case|system|system-once|write-once|disk-full"`.
`fail=disk-full` writes part of the result (a .vtp, half of result.vtkhdf) and then fails as a full disk does
(OSError ENOSPC), while the file `<results folder>/DISK_FULL` says so: it holds the number of result writes
still to fail (decremented by each), or `always`. Without that file the case runs normally.
"""
from __future__ import annotations

import errno
import json
import os
import struct
import time
import zlib
from pathlib import Path

from solver.errors import Cancelled, CaseError


def _record(event: str, out_dir: Path, **extra) -> None:
    path = os.environ.get("WOUNDSIM_TEST_RECORD")
    if not path:
        return
    line = json.dumps({"event": event, "job": out_dir.parent.name, "attempt": out_dir.name, "pid": os.getpid(),
                       "t": time.time(), **extra}) + "\n"
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def _png(width: int = 4, height: int = 3) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + bytes([200, 30, 30] * width) for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def _options(title: str) -> dict:
    opts = {"chunks": "3", "dt": "0.02", "fail": ""}
    for part in title.split():
        if "=" in part:
            k, v = part.split("=", 1)
            opts[k] = v
    return opts


def autogroup() -> str | None:
    """This process's scheduler autogroup and its nice ("/autogroup-12 nice 10"), None without autogroups.

    The file reads empty where the process is not in an autogroup although the kernel has them: a task in a
    cgroup of its own with the cpu controller (containers, CI runners) is scheduled by that cgroup instead."""
    try:
        with open("/proc/self/autogroup") as fh:
            return fh.read().strip() or None
    except OSError:
        return None


def run(scene, out_dir: Path, progress, should_cancel, threads: int) -> dict:
    opts = _options(scene.title)
    chunks, dt, fail = int(opts["chunks"]), float(opts["dt"]), opts["fail"]
    first_attempt = out_dir.name.startswith("attempt-1-")
    _record("start", out_dir, threads=threads, numba_threads=os.environ.get("NUMBA_NUM_THREADS"), nice=os.nice(0),
            autogroup=autogroup())
    speed = scene.impact_velocity_m_s
    for i in range(chunks):
        if should_cancel():
            _record("cancelled", out_dir)
            raise Cancelled("cancelled on request")
        time.sleep(dt)
        frac = (i + 1) / chunks
        progress({"fraction": frac, "sim_time_ms": 0.01 * (i + 1), "steps": 100 * (i + 1),
                  "eta_s": dt * (chunks - i - 1), "depth_mm": 1.5 * (i + 1), "speed_m_s": speed * (1 - 0.5 * frac),
                  "message": f"chunk {i + 1}/{chunks}"})
    if fail == "case":
        raise CaseError("the projectile left the block through its side (test)")
    if fail == "system" or (fail == "system-once" and first_attempt):
        raise RuntimeError("simulated crash with a secret path /srv/secret")
    if fail == "write-once" and first_attempt:
        raise OSError(28, "No space left on device", str(out_dir / "result.vtkhdf"))
    if fail == "disk-full" and _disk_full(out_dir.parent.parent / DISK_FULL):
        (out_dir / "web").mkdir(exist_ok=True)
        (out_dir / "web" / "step_0000.vtp").write_text('<?xml version="1.0"?><VTKFile type="PolyData">')
        with (out_dir / "result.vtkhdf").open("wb") as fh:
            fh.write(b"\x89HDF\r\n\x1a\n" + bytes(8))             # the first part went to disk, then:
            _record("disk-full", out_dir)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(out_dir / "result.vtkhdf"))
    (out_dir / "web").mkdir(exist_ok=True)
    (out_dir / "plots").mkdir(exist_ok=True)
    (out_dir / "result.vtkhdf").write_bytes(RESULT_VTKHDF)
    (out_dir / "web" / "step_0000.vtp").write_text(
        '<?xml version="1.0"?><VTKFile type="PolyData" version="1.0"><PolyData></PolyData></VTKFile>')
    (out_dir / "web" / "manifest.json").write_text(json.dumps({"times": [0.0], "files": ["step_0000.vtp"]}))
    (out_dir / "plots" / "depth.png").write_bytes(_png())
    (out_dir / "plots" / "depth.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="4" height="3"/>')
    summary = {
        "headline": {"depth_of_penetration_mm": 1.5 * chunks, "exit_velocity_m_s": None,
                     "impact_velocity_m_s": speed},
        "histories": {"time_ms": [0.01 * (i + 1) for i in range(chunks)],
                      "depth_mm": [1.5 * (i + 1) for i in range(chunks)]},
        "effects": [{"name": "rigid_projectile", "on": True, "reason": "test executor"}],
        "files": [{"name": "result.vtkhdf", "description": "temporal VTKHDF result"}],
        "timings": {"wall_s": dt * chunks},
    }
    (out_dir / "summary.json").write_text(json.dumps(summary))
    _record("done", out_dir)
    return summary


DISK_FULL = "DISK_FULL"
RESULT_VTKHDF = b"\x89HDF\r\n\x1a\n" + bytes(64)       # what a complete result.vtkhdf of this executor holds


def _disk_full(marker: Path) -> bool:
    """Whether this result write fails (see the module docstring); one attempt runs at a time per case."""
    try:
        left = marker.read_text().strip()
    except FileNotFoundError:
        return False
    if left == "always":
        return True
    if int(left) <= 0:
        return False
    marker.write_text(str(int(left) - 1))
    return True


def read_record(path: str | Path) -> list[dict]:
    p = Path(path)
    if not p.exists():
        return []
    return [json.loads(line) for line in p.read_text().splitlines() if line.strip()]


def die(scene, out_dir: Path, progress, should_cancel, threads: int) -> dict:
    """A solver process killed from outside (as the OOM killer would)."""
    import signal
    _record("start", out_dir)
    os.kill(os.getpid(), signal.SIGKILL)
    raise AssertionError("unreachable")
