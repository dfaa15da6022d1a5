"""`woundsim-worker`: claims cases from the queue and runs each in a spawned solver process.

One worker process supervises `--processes N` slots. A slot claims a job (a lease), hands it to a
fresh `spawn`ed solver process (numba's OpenMP layer kills a child forked after a parallel region) --
one the slot started while it waited for work, so that its libraries are already loaded
(`WOUNDSIM_WARM_SOLVER`, worker.runner), or one started then --
copies the solver's progress into the job row (throttled; every write also renews the lease and reads
the cancel flag), and settles the job when the process ends: successful (fenced on the lease),
failed "case" (solver.errors.CaseError), failed "system" or back to the queue (anything else, while
attempts remain), or dismissed (cancelled).

SIGTERM / SIGINT: stop claiming; running cases get `--grace-s` to finish, then their solver is
stopped and the lease released without counting the attempt. A second signal releases at once.
A worker killed with SIGKILL releases nothing: its leases expire and other workers take the cases over.
"""
from __future__ import annotations

import argparse
import logging
import mimetypes
import multiprocessing as mp
import os
import random
import shutil
import signal
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

from sqlalchemy.exc import SQLAlchemyError

from app import queue
from app.db import make_engine, migrate
from app.settings import Settings, log_level
from worker import runner

log = logging.getLogger("woundsim.worker")

PROGRESS_WRITE_INTERVAL_S = 1.0     # at most one progress write per job per second
KILL_GRACE_S = 5.0                  # SIGTERM → SIGKILL for a solver process that will not stop
CANCEL_GRACE_S = 30.0               # a cancelled solver gets this long to reach its next chunk


def _percent(fraction) -> int:
    try:
        f = float(fraction)
    except (TypeError, ValueError):
        return 0
    return round(100 * f) if f == f else 0


def retry_delay_s(attempts: int) -> float:
    """Back-off before a case that failed for system reasons is started again."""
    return min(300.0, 2.0 ** attempts)


# ---- result files -----------------------------------------------------------------------------

MEDIA_TYPES = {
    ".vtkhdf": "application/x-hdf5", ".hdf5": "application/x-hdf5", ".h5": "application/x-hdf5",
    ".vtp": "application/xml", ".vtu": "application/xml", ".pvd": "application/xml",
    ".json": "application/json", ".png": "image/png", ".svg": "image/svg+xml", ".csv": "text/csv",
    ".txt": "text/plain", ".log": "text/plain", ".zip": "application/zip", ".yaml": "application/yaml",
}


def media_type(name: str) -> str:
    ext = os.path.splitext(name)[1].lower()
    return MEDIA_TYPES.get(ext) or mimetypes.guess_type(name)[0] or "application/octet-stream"


def list_result_files(root: Path) -> list[dict]:
    """Every regular file under root (no links, no partial writes), as the results table stores them."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames[:] = sorted(d for d in dirnames if not os.path.islink(os.path.join(dirpath, d)))
        for f in sorted(filenames):
            p = Path(dirpath, f)
            if p.is_symlink() or not p.is_file() or f.endswith((".partial", ".tmp")):
                continue
            name = p.relative_to(root).as_posix()
            out.append({"name": name, "size": p.stat().st_size, "media_type": media_type(name)})
    return out


def make_result_dir(out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)


def _read_summary(out_dir: Path, returned: dict | None) -> dict:
    import json
    path = out_dir / "summary.json"
    if path.is_file():
        with path.open() as fh:
            summary = json.load(fh)
        if not isinstance(summary, dict):
            raise ValueError("summary.json does not hold an object")
        return summary
    if returned is not None:
        json.dumps(returned)          # must be storable
        return returned
    raise FileNotFoundError("the solver wrote no summary.json")


# ---- the supervisor ---------------------------------------------------------------------------

class SolverProcess:
    """A spawned solver process (worker.runner.solver_process), its pipes and its cancel flag."""

    def __init__(self, proc, recv, assignment, cancel_event):
        self.proc, self.recv, self.assignment, self.cancel_event = proc, recv, assignment, cancel_event

    def assign(self, inputs: dict, out_dir: Path) -> bool:
        """Send the process its case (once); False if it is gone."""
        try:
            self.assignment.send((inputs, str(out_dir)))
            return True
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
            return False
        finally:
            self.assignment.close()

    def discard(self) -> None:
        """End a process that has no case: closing its case pipe ends it once loaded; one still loading
        its libraries is terminated (it has written nothing)."""
        self.assignment.close()
        self.proc.join(0.5)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(KILL_GRACE_S)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join(KILL_GRACE_S)
        self.recv.close()


class Worker:
    def __init__(self, settings: Settings, processes: int = 1, *, threads: int | None = None,
                 grace_s: float = 8.0, exit_when_idle: bool = False, parent_pid: int | None = None):
        self.settings = settings
        self.processes = max(1, processes)
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        self.threads = threads or settings.threads or max(1, cpus // self.processes)
        self.grace_s = grace_s
        self.exit_when_idle = exit_when_idle
        self.parent_pid = parent_pid
        self.engine = make_engine(settings.database_url)
        self.host = socket.gethostname()
        self.id = f"{self.host}:{os.getpid()}:{uuid.uuid4().hex[:6]}"
        self.stopping = threading.Event()     # no new claims; running cases get grace_s
        self.abort = threading.Event()        # release running cases now
        self.stop_deadline = float("inf")
        self.idle_slots: set[int] = set()
        self._lock = threading.Lock()
        self.ctx = mp.get_context("spawn")
        self.spares: dict[int, SolverProcess] = {}     # per slot: a solver process waiting for its case

    # signals are installed by run() in the main thread
    def request_stop(self, *_):
        if self.stopping.is_set():
            log.warning("second stop request: releasing running cases now")
            self.abort.set()
        else:
            log.info("stop requested: finishing running cases (up to %.0f s), claiming no more", self.grace_s)
            self.stop_deadline = time.monotonic() + self.grace_s
            self.stopping.set()

    def run(self) -> int:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, self.request_stop)
            signal.signal(signal.SIGINT, self.request_stop)
        migrate(self.engine)
        settings = self.settings
        settings.results_dir.mkdir(parents=True, exist_ok=True)
        from solver import __version__
        queue.register_worker(self.engine, self.id, self.host, os.getpid(), self.processes, __version__)
        log.info("worker %s: %d solver process(es) × %d thread(s), lease %.1f s, executor %s, database %s",
                 self.id, self.processes, self.threads, settings.lease_s, settings.executor,
                 self.engine.url.render_as_string(hide_password=True))
        slots = [threading.Thread(target=self._slot_loop, args=(i,), name=f"slot-{i}", daemon=True)
                 for i in range(self.processes)]
        for t in slots:
            t.start()
        beat = max(0.5, settings.lease_s / 3)
        try:
            while any(t.is_alive() for t in slots):
                for t in slots:
                    t.join(timeout=beat / len(slots))
                if self.parent_pid is not None and os.getppid() != self.parent_pid:
                    log.warning("parent process gone: stopping")
                    self.request_stop()
                try:
                    queue.worker_alive(self.engine, self.id)
                except SQLAlchemyError as exc:
                    log.warning("database unavailable for the worker heartbeat: %s", exc.__class__.__name__)
        finally:
            try:
                queue.worker_stopped(self.engine, self.id)
            except SQLAlchemyError:
                pass
            self.engine.dispose()
        log.info("worker %s stopped", self.id)
        return 0

    # ---- solver processes
    def _start_solver(self) -> "SolverProcess":
        recv, send = self.ctx.Pipe(duplex=False)
        assign_recv, assign_send = self.ctx.Pipe(duplex=False)
        cancel_event = self.ctx.Event()
        proc = self.ctx.Process(target=runner.solver_process, name="woundsim-solver",
                                args=(self.settings.executor, self.threads, assign_recv, send, cancel_event,
                                      os.getpid(), self.settings.solver_nice))
        proc.start()
        send.close()
        assign_recv.close()
        return SolverProcess(proc, recv, assign_send, cancel_event)

    def _solver_for(self, slot: int, job_id: str, inputs: dict, out_dir: Path) -> "SolverProcess":
        """The slot's waiting solver process (or a new one) with the case sent to it."""
        solver = self.spares.pop(slot, None)
        if solver is not None:
            if solver.proc.is_alive() and solver.assign(inputs, out_dir):
                return solver
            log.warning("slot %d: its waiting solver process had ended (exit code %s); starting one",
                        slot, solver.proc.exitcode)
            solver.discard()
        solver = self._start_solver()
        if not solver.assign(inputs, out_dir):
            log.warning("slot %d: a new solver process ended before it took job %s", slot, job_id)
        return solver

    def _keep_spare(self, slot: int) -> None:
        """Start the slot's next solver process now, while the slot waits for work (never while a case runs:
        the loading would take the running case's CPU)."""
        if self.settings.warm_solver and slot not in self.spares and not self.stopping.is_set():
            self.spares[slot] = self._start_solver()

    def _drop_spare(self, slot: int) -> None:
        solver = self.spares.pop(slot, None)
        if solver is not None:
            solver.discard()

    def _slot_loop(self, slot: int) -> None:
        try:
            self._claim_loop(slot)
        finally:
            self._drop_spare(slot)

    def _claim_loop(self, slot: int) -> None:
        poll = self.settings.poll_s
        failures = 0
        while not self.stopping.is_set():
            self._keep_spare(slot)
            try:
                claim = queue.claim(self.engine, self.id, self.settings.lease_s)
                failures = 0
            except SQLAlchemyError as exc:
                failures += 1
                log.warning("slot %d: claim failed (%s); retrying", slot, exc.__class__.__name__)
                self.stopping.wait(min(30.0, poll * 2 ** min(failures, 5)))
                continue
            if claim is None:
                if self.exit_when_idle and not self._waiting_jobs():
                    with self._lock:
                        self.idle_slots.add(slot)
                        if len(self.idle_slots) == self.processes:
                            self.stopping.set()
                            return
                self.stopping.wait(poll * random.uniform(0.5, 1.5))
                continue
            with self._lock:
                self.idle_slots.discard(slot)
            try:
                self._run_case(slot, claim)
            except Exception:
                log.exception("slot %d: unexpected error supervising job %s", slot, claim.job_id)

    def _waiting_jobs(self) -> int:
        """Queued jobs not claimable yet (a retry in its back-off): --exit-when-idle waits for them."""
        try:
            return queue.list_jobs(self.engine, None, ["accepted"], limit=1)[1]
        except SQLAlchemyError:
            return 1

    def _run_case(self, slot: int, claim: queue.Claim) -> None:
        settings = self.settings
        job_id = claim.job_id
        rel_dir = f"{job_id}/attempt-{claim.attempts}-{claim.token[:8]}"
        out_dir = settings.results_dir / rel_dir
        try:
            make_result_dir(out_dir)
        except OSError as exc:            # disk full, read-only, permissions: the case cannot start here
            log.error("slot %d: job %s: cannot create its result folder %s: %s", slot, job_id, out_dir, exc)
            what = runner.storage_problem(exc) or type(exc).__name__
            self._fail(slot, claim, "system", f"the result folder could not be created: {what}")
            return
        log.info("slot %d: job %s attempt %d/%d", slot, job_id, claim.attempts, claim.max_attempts)

        solver = self._solver_for(slot, job_id, claim.inputs, out_dir)
        proc, recv, cancel_event = solver.proc, solver.recv, solver.cancel_event
        try:
            outcome, lease_lost, released = self._supervise(slot, claim, proc, recv, cancel_event)
        except Exception:                  # a bug here must not leave a solver running unsupervised
            log.exception("slot %d: error supervising job %s; stopping its solver", slot, job_id)
            self._stop_process(proc)
            outcome, lease_lost, released = ("system", "SupervisorError", "see the log above"), False, False
        proc.join(KILL_GRACE_S)
        if proc.is_alive():
            self._stop_process(proc)
        recv.close()
        self._settle(slot, claim, out_dir, rel_dir, proc.exitcode, outcome, lease_lost, released)

    def _supervise(self, slot: int, claim: queue.Claim, proc, recv, cancel_event):
        """Relay progress, renew the lease, pass on cancellation, until the solver process ends.
        Returns (outcome message or None, lease lost, released on shutdown)."""
        settings, job_id = self.settings, claim.job_id
        hb_interval = max(0.2, settings.lease_s / 3)
        last_hb = last_write = time.monotonic()
        pending: dict | None = None
        outcome: tuple | None = None
        cancel_deadline = exit_deadline = float("inf")
        eof = False
        while True:
            if not eof:
                try:
                    if recv.poll(0.2):
                        msg = recv.recv()
                        if msg[0] == "progress":
                            pending = msg[1]
                        else:
                            outcome = msg
                            exit_deadline = time.monotonic() + KILL_GRACE_S
                except (EOFError, OSError):
                    eof = True
            else:
                proc.join(0.2)
            now = time.monotonic()
            if eof and not proc.is_alive():
                return outcome, False, False
            if now > exit_deadline:          # reported its outcome but does not exit
                self._stop_process(proc)
                return outcome, False, False
            due_progress = pending is not None and now - last_write >= PROGRESS_WRITE_INTERVAL_S
            if due_progress or now - last_hb >= hb_interval:
                try:
                    if pending is not None:
                        hb = queue.heartbeat(self.engine, job_id, claim.token, settings.lease_s,
                                             progress=_percent(pending.get("fraction")), info=pending,
                                             message=None if pending.get("message") is None
                                             else str(pending["message"]))
                        pending, last_write = None, now
                    else:
                        hb = queue.heartbeat(self.engine, job_id, claim.token, settings.lease_s)
                    last_hb = now
                    if not hb.held:
                        log.warning("slot %d: lease on job %s lost; stopping its solver", slot, job_id)
                        self._stop_process(proc)
                        return outcome, True, False
                    if hb.cancel_requested and not cancel_event.is_set():
                        log.info("slot %d: job %s cancelled; asking the solver to stop", slot, job_id)
                        cancel_event.set()
                        cancel_deadline = now + CANCEL_GRACE_S
                except SQLAlchemyError as exc:
                    log.warning("slot %d: heartbeat failed (%s); will retry", slot, exc.__class__.__name__)
                    last_hb = now
            if now > cancel_deadline and proc.is_alive():
                log.warning("slot %d: solver of job %s did not stop after cancel; killing it", slot, job_id)
                self._stop_process(proc)
                return ("cancelled", "cancelled (solver stopped by force)"), False, False
            if outcome is None and (self.abort.is_set() or (self.stopping.is_set() and now > self.stop_deadline)):
                log.info("slot %d: worker stopping; releasing job %s", slot, job_id)
                self._stop_process(proc)
                return None, False, True

    def _stop_process(self, proc) -> None:
        if not proc.is_alive():
            return
        proc.terminate()
        proc.join(KILL_GRACE_S)
        if proc.is_alive():
            proc.kill()
            proc.join(KILL_GRACE_S)

    def _settle(self, slot, claim, out_dir: Path, rel_dir: str, exitcode, outcome, lease_lost, released) -> None:
        job_id, token, e = claim.job_id, claim.token, self.engine
        if lease_lost:
            return
        if released:
            if queue.release(e, job_id, token):
                log.info("slot %d: job %s returned to the queue", slot, job_id)
            shutil.rmtree(out_dir, ignore_errors=True)
            return
        kind = outcome[0] if outcome else None
        if kind == "ok":
            try:
                summary = _read_summary(out_dir, outcome[1])
                files = list_result_files(out_dir)
            except Exception as exc:
                log.exception("slot %d: job %s: result unreadable", slot, job_id)
                what = runner.storage_problem(exc)
                if what is not None:                            # frees the room; never listed
                    shutil.rmtree(out_dir, ignore_errors=True)
                self._fail(slot, claim, "system", f"the result could not be read ({what or type(exc).__name__})")
                return
            if queue.finish(e, job_id, token, result_dir=rel_dir, summary=summary, files=files):
                log.info("slot %d: job %s successful (%d files)", slot, job_id, len(files))
                for sibling in out_dir.parent.iterdir():     # earlier attempts' partial output
                    if sibling != out_dir and sibling.name.startswith("attempt-"):
                        shutil.rmtree(sibling, ignore_errors=True)
            else:
                log.warning("slot %d: job %s finished after its lease was lost; result discarded", slot, job_id)
        elif kind == "case":
            self._fail(slot, claim, "case", outcome[1])
        elif kind == "cancelled":
            queue.dismiss(e, job_id, token, message=outcome[1] if outcome[1] else "cancelled")
            log.info("slot %d: job %s dismissed", slot, job_id)
            shutil.rmtree(out_dir, ignore_errors=True)
        elif kind == "storage":
            log.error("slot %d: job %s: writing the result failed: %s\n%s", slot, job_id, outcome[1], outcome[2])
            shutil.rmtree(out_dir, ignore_errors=True)     # the partial output: frees the room, is never listed
            self._fail(slot, claim, "system",
                       f"the result could not be written: {outcome[1]} in the service's results folder")
        elif kind == "system":
            log.error("slot %d: job %s: solver raised %s\n%s", slot, job_id, outcome[1], outcome[2])
            self._fail(slot, claim, "system",
                       f"internal error in the solver ({outcome[1]}); the details are in the worker's log")
        else:
            how = (f"killed by signal {-exitcode}" if exitcode is not None and exitcode < 0
                   else f"exit code {exitcode}")
            hint = " (possibly out of memory)" if exitcode == -signal.SIGKILL else ""
            log.error("slot %d: job %s: solver process died without a result: %s", slot, job_id, how)
            self._fail(slot, claim, "system", f"the solver process died ({how}){hint}")

    def _fail(self, slot, claim, kind: str, message: str) -> None:
        status = queue.fail(self.engine, claim.job_id, claim.token, kind=kind, error=message,
                            retry_delay_s=retry_delay_s(claim.attempts))
        log.info("slot %d: job %s %s: %s", slot, claim.job_id,
                 {"accepted": "will be retried", "failed": "failed", None: "lost its lease"}[status], message)


# ---- command line ------------------------------------------------------------------------------

def add_worker_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--processes", "-n", type=int, default=1, help="solver processes (cases at once), default 1")
    p.add_argument("--threads", type=int, default=None,
                   help="numba threads per solver process (default WOUNDSIM_THREADS or CPUs ÷ processes)")
    p.add_argument("--data-dir", default=None, help="data folder (default WOUNDSIM_DATA_DIR or ./data)")
    p.add_argument("--grace-s", type=float, default=8.0,
                   help="on SIGTERM, how long running cases may take to finish before their lease is released")
    p.add_argument("--exit-when-idle", action="store_true",
                   help="stop once no case is queued (cases waiting for a retry count as queued)")
    p.add_argument("--parent-pid", type=int, default=None, help=argparse.SUPPRESS)


def configure_logging() -> None:
    logging.basicConfig(level=log_level(),
                        format="%(asctime)s %(levelname)s %(name)s[%(process)d] %(message)s")


def run_worker(args: argparse.Namespace) -> int:
    configure_logging()
    settings = Settings.from_env(data_dir=args.data_dir)
    return Worker(settings, args.processes, threads=args.threads, grace_s=args.grace_s,
                  exit_when_idle=args.exit_when_idle, parent_pid=args.parent_pid).run()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="woundsim-worker", description=__doc__.split("\n\n")[0])
    add_worker_arguments(p)
    return p


def main(argv: list[str] | None = None) -> int:
    return run_worker(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
