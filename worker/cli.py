"""The service commands of `woundsim`: `serve` (API + local workers) and `worker`.

`add_service_commands(subparsers)` adds both to the `woundsim` parser (woundsim/cli.py); each sets
`func`, called with the parsed namespace and returning the exit code. `python -m worker.cli serve …`
runs them without the rest of the command line.
"""
from __future__ import annotations

import argparse
import ipaddress
import logging
import os
import signal
import subprocess
import sys

from worker.main import add_worker_arguments, configure_logging, run_worker

log = logging.getLogger("woundsim.serve")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def add_service_commands(subparsers) -> None:
    serve = subparsers.add_parser(
        "serve", help="run the web API with local workers",
        description="Start the API (OpenAPI docs at /docs) and N local worker processes. Without DATABASE_URL the "
                    "queue is a SQLite file in the data folder.")
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to bind (default 127.0.0.1; any other needs WOUNDSIM_TOKENS)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--workers", type=int, default=1,
                       help="local solver processes (cases at once); 0 runs the API alone (default 1)")
    serve.add_argument("--api-processes", type=int, default=default_api_processes(), metavar="N",
                       help="API server processes sharing the port (default: 2 on a machine with 2 or more CPUs, "
                            "else 1): a second one keeps status reads fast while solvers fill the other cores "
                            "(app/README.md, load)")
    serve.add_argument("--data-dir", default=None, help="data folder (default WOUNDSIM_DATA_DIR or ./data)")
    serve.add_argument("--log-level", default="info", choices=["debug", "info", "warning", "error"])
    serve.set_defaults(func=run_serve)

    worker = subparsers.add_parser(
        "worker", help="claim and run cases from the queue (same as woundsim-worker)",
        description="Claim cases from the queue (DATABASE_URL or the SQLite file in the data folder) and run them.")
    add_worker_arguments(worker)
    worker.set_defaults(func=run_worker)


def server_process_app():
    """The app of one of uvicorn's server processes (`serve --api-processes N`, N > 1).

    It ends with serve: uvicorn's supervisor stops its server processes when it is stopped, but one
    killed outright (SIGKILL, out of memory) would leave them serving the port as orphans, so each asks
    the kernel for SIGKILL when its parent dies (Linux PR_SET_PDEATHSIG; elsewhere it does without).
    SIGKILL, not SIGTERM: a restarted serve binds the same port at once, which a process still draining
    its connections would hold (the API restart test does exactly that)."""
    _terminate_with_parent()
    from app.main import create_app
    return create_app()


def _terminate_with_parent() -> None:
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:          # the parent died before the request took effect
        os._exit(1)


def default_api_processes() -> int:
    return 2 if (os.cpu_count() or 1) >= 2 else 1


def run_serve(args: argparse.Namespace) -> int:
    configure_logging()
    from app.settings import Settings, SettingsError
    try:
        settings = Settings.from_env(data_dir=args.data_dir)
    except SettingsError as exc:
        print(f"woundsim serve: {exc}", file=sys.stderr)
        return 2
    if not is_loopback(args.host) and not settings.auth_enabled:
        print(f"woundsim serve: refusing to bind {args.host}: without WOUNDSIM_TOKENS the service has no "
              "authentication and binds to 127.0.0.1 only. Set WOUNDSIM_TOKENS=name:token,... to serve on a network.",
              file=sys.stderr)
        return 2
    if args.api_processes < 1:
        print("woundsim serve: --api-processes must be at least 1", file=sys.stderr)
        return 2
    import uvicorn

    from app.main import create_app
    app = create_app(settings)           # migrates the database before any worker starts
    env = {**os.environ, "WOUNDSIM_DATA_DIR": str(settings.data_dir), "DATABASE_URL": settings.database_url}
    worker = None
    if args.workers > 0:
        worker = subprocess.Popen(
            [sys.executable, "-m", "worker", "--processes", str(args.workers), "--data-dir", str(settings.data_dir),
             "--parent-pid", str(os.getpid())],
            env=env, start_new_session=True)   # Ctrl-C reaches serve only; serve stops the worker once
    print(f"woundsim: API on http://{args.host}:{args.port} (docs /docs, {args.api_processes} server process(es)), "
          f"{args.workers} local solver process(es), data in {settings.data_dir}", file=sys.stderr, flush=True)
    try:
        if args.api_processes == 1:
            uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level, timeout_graceful_shutdown=5)
        else:
            # uvicorn's supervisor spawns the server processes; each builds its app from the same environment.
            # Any process may answer any request: all state is in the database, and what a process keeps in
            # memory is about finished jobs, which never change (app/finished.py)
            os.environ.update(env)
            uvicorn.run("worker.cli:server_process_app", factory=True, workers=args.api_processes, host=args.host,
                        port=args.port, log_level=args.log_level, timeout_graceful_shutdown=5)
    finally:
        if worker is not None and worker.poll() is None:
            worker.send_signal(signal.SIGTERM)
            try:
                worker.wait(timeout=30)
            except subprocess.TimeoutExpired:
                worker.kill()
                worker.wait()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="woundsim", description="woundsim service commands")
    add_service_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
