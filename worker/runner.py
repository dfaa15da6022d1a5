"""The solver process: one per case, started with the `spawn` method by the worker's slot.

It imports the solver (and so numba) — the supervising worker and the API never do. It loads the executor's
module first (and calls that module's `preload()` where it has one: `solver.run.preload` imports the mesh,
kernels, output and plotting libraries, 2.5 s in a fresh process), then waits for its case on a second pipe
as `(scene inputs, result folder)`. So a slot can start its next solver process while it waits for
work (worker.main, `WOUNDSIM_WARM_SOLVER`), and a case claimed then starts on loaded libraries; it still gets
a process of its own. A process whose case pipe closes before a case comes (the worker stopping) exits. It
talks to its slot through a one-way pipe of messages:

    ("progress", {...})                 a progress dict of the solver (throttled here)
    ("ok", summary | None)              run finished; summary.json is in out_dir
    ("case", message)                   solver.errors.CaseError: the case itself failed
    ("cancelled", message)              solver.errors.Cancelled after should_cancel() said so
    ("storage", message, traceback)     a write failed for want of room or a writable disk (ENOSPC, EDQUOT,
                                        EROFS, EIO): `storage_problem`'s message, without paths
    ("system", message, traceback)      anything else; the traceback is for the worker's log only

If the slot's process dies (SIGKILL), the pipe breaks or the parent pid changes; the next progress
or cancel check then ends this process at once and removes its partial output, so an orphan never
keeps computing (or leaves files of) a case that another worker has taken over.
"""
from __future__ import annotations

import errno
import importlib
import math
import os
import shutil
import signal
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Callable

PROGRESS_MIN_INTERVAL_S = 0.25
EXIT_ORPHANED = 3


def load_executor(spec: str) -> Callable[..., Any]:
    """`"package.module:function"` → the function."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise ValueError(f"executor {spec!r} must be 'module:function'")
    fn = importlib.import_module(module_name)
    for part in attr.split("."):
        fn = getattr(fn, part)
    if not callable(fn):
        raise TypeError(f"executor {spec!r} is not callable")
    return fn


def preload_executor(spec: str) -> Callable[..., Any]:
    """Load the executor and what its module's `preload()` (if it has one) imports ahead of a case."""
    fn = load_executor(spec)
    preload = getattr(importlib.import_module(spec.partition(":")[0]), "preload", None)
    if callable(preload):
        preload()
    return fn


ASSIGNMENT_POLL_S = 1.0      # how often a solver process waiting for its case checks that its worker lives


def wait_for_case(assignment, parent_pid: int) -> tuple | None:
    """The (inputs, result folder) the slot sends; None when the slot closed the pipe unused or the
    worker died (the process then has nothing to clean up: no case, no output)."""
    while True:
        try:
            if assignment.poll(ASSIGNMENT_POLL_S):
                return tuple(assignment.recv())
        except (EOFError, OSError):
            return None
        if os.getppid() != parent_pid:
            return None


STORAGE_ERRNOS = {errno.ENOSPC: "no space left on device", errno.EDQUOT: "disk quota exceeded",
                  errno.EROFS: "read-only file system", errno.EIO: "input/output error"}


def storage_problem(exc: BaseException | None) -> str | None:
    """`"no space left on device (ENOSPC)"` when exc (or an exception it was raised from, as writers that wrap
    OSError do) is a failed write for want of room or a writable disk; None for anything else. The message
    names no path: it is shown to the user."""
    seen = 0
    while exc is not None and seen < 8:
        if isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS:
            return f"{STORAGE_ERRNOS[exc.errno]} ({errno.errorcode[exc.errno]})"
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return None


def _plain(value: Any) -> Any:
    """Progress values as JSON scalars (numpy numbers → float/int; NaN/inf → None)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    try:
        f = float(value)
    except (TypeError, ValueError):
        return str(value)[:200]
    return f if math.isfinite(f) else None


def lower_priority(nice: int) -> None:
    """Batch work: run below the API and the supervisor's lease renewals (Settings.solver_nice).

    On Linux with autogroups (kernel.sched_autogroup_enabled, the default of most distributions) the
    CPU is shared between *sessions* first, and a process's nice counts only against the others of its
    session: `woundsim serve` starts its workers in a session of their own, so a solver at nice 10 would
    still take half the machine from the API. A session of its own, with that session's autogroup at the
    same nice, makes the nice count against everything else. Where the process sits in a cgroup with the
    cpu controller (containers, CI runners) the kernel schedules by that cgroup and not by autogroups, and
    the nice alone orders it against the API. Both steps are best effort."""
    try:
        os.nice(nice)
    except OSError:
        pass
    try:
        os.setsid()              # a spawned child is no group leader, so this succeeds
        with open("/proc/self/autogroup", "w") as fh:
            fh.write(str(nice))
    except OSError:              # no autogroups (other kernels, other systems), or the kernel's rate limit
        pass


def solver_process(executor: str, threads: int, assignment, conn, cancel_event, parent_pid: int,
                   nice: int = 0) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)          # the supervisor decides when to stop us
    if nice > 0:
        lower_priority(min(nice, 19))
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = str(threads)                     # before numba/numpy are imported
    loaded: dict[str, Any] = {}

    def load() -> None:
        try:
            loaded["fn"] = preload_executor(executor)
        except BaseException:  # noqa: BLE001 - reported as the case's system failure once a case comes
            loaded["failure"] = traceback.format_exc()

    # loading in a thread, so that a case that comes while it runs is told why it waits (a cold kernel
    # cache takes minutes to compile, solver/kernels/warmup.py)
    loader = threading.Thread(target=load, name="solver-preload", daemon=True)
    loader.start()
    case = wait_for_case(assignment, parent_pid)
    if case is None:
        os._exit(0)
    inputs, out_dir = case

    def orphaned() -> bool:
        return os.getppid() != parent_pid

    def abandon() -> None:
        """End an orphan: its partial output goes with it. The attempt that took the case over removes
        earlier attempts' folders when it succeeds, but an orphan still writing (a snapshot, a plot)
        until its next check would leave files behind after that (seen once under load, session 19:
        the killed worker's attempt folder was still there after the other worker's success)."""
        shutil.rmtree(out_dir, ignore_errors=True)
        os._exit(EXIT_ORPHANED)

    def send(msg) -> None:
        try:
            conn.send(msg)
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
            if orphaned():
                abandon()
            os._exit(EXIT_ORPHANED)      # the slot is alive and closed the pipe: it settles out_dir

    last_sent = [0.0]

    def progress(info: dict) -> None:
        if orphaned():
            abandon()
        now = time.monotonic()
        fraction = info.get("fraction") if isinstance(info, dict) else None
        if now - last_sent[0] < PROGRESS_MIN_INTERVAL_S and not (fraction is not None and fraction >= 1.0):
            return
        last_sent[0] = now
        send(("progress", {str(k): _plain(v) for k, v in dict(info).items()}))

    def should_cancel() -> bool:
        if orphaned():
            abandon()
        return cancel_event.is_set()

    try:
        from solver.errors import Cancelled, CaseError
    except Exception:  # pragma: no cover - the solver package is part of the install
        send(("system", "the solver package cannot be imported", traceback.format_exc()))
        return
    if loader.is_alive():
        progress({"fraction": 0.0, "message": "loading the solver's libraries (after an install or update its "
                                              "kernels are compiled first: about 3 min on 2 cores)"})
        loader.join()
    fn = loaded.get("fn")
    if fn is None:
        send(("system", "the executor could not be loaded", loaded.get("failure")))
        return
    try:
        from pydantic import ValidationError
        from solver.scene import Scene, describe_validation_error
        try:
            scene = Scene.model_validate(inputs)
        except ValidationError as exc:
            fields = "; ".join(f"{e['field']}: {e['message']}" for e in describe_validation_error(exc))
            raise CaseError(f"the stored scene no longer validates: {fields}") from None
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        summary = fn(scene, out, progress, should_cancel, threads)
        send(("ok", summary if isinstance(summary, dict) else None))
    except Cancelled as exc:
        send(("cancelled", str(exc) or "cancelled on request"))
    except CaseError as exc:
        send(("case", str(exc) or "the case could not be simulated"))
    except BaseException as exc:  # noqa: BLE001 - everything else is a system failure
        what = storage_problem(exc)
        if what is not None:
            send(("storage", what, traceback.format_exc()))
        else:
            send(("system", type(exc).__name__, traceback.format_exc()))
    finally:
        try:
            conn.close()
        except OSError:
            pass
