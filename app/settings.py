"""Every setting the service reads from the environment, read in this one place.

| Variable | Default | Meaning |
|---|---|---|
| `DATABASE_URL` | `sqlite:///<data dir>/woundsim.db` | SQLAlchemy URL. `postgresql+psycopg://user@host/db` lets many worker hosts share one queue; a plain `postgresql://` URL is read as psycopg 3. |
| `WOUNDSIM_DATA_DIR` | `./data` | the SQLite file and the results folder (`<data dir>/jobs/<job id>/…`); on several hosts this folder must be shared (the compose file mounts one volume). |
| `WOUNDSIM_TOKENS` | unset | comma-separated bearer tokens, each `name:token` or a bare `token` (its owner name is then `token-` + the first 8 hex digits of its SHA-256). Set: every API call needs `Authorization: Bearer <token>` and each token sees only its own jobs. Unset: no authentication, and `woundsim serve` binds to loopback only. |
| `WOUNDSIM_MAX_ELEMENTS` | `3000000` | largest estimated element count accepted for a submitted case. |
| `WOUNDSIM_LEASE_S` | `30` | lease of a claimed case; workers renew it every third of this. A worker that dies is noticed after at most this long. |
| `WOUNDSIM_MAX_ATTEMPTS` | `3` | how often a case is started before a system failure is final. |
| `WOUNDSIM_EXECUTOR` | `solver.run:run_case` | `module:function` the worker's solver process runs (signature of `solver.run.run_case`). |
| `WOUNDSIM_THREADS` | CPU count ÷ solver processes | numba threads per solver process. |
| `WOUNDSIM_SOLVER_NICE` | `10` | how far each solver process lowers its own CPU priority (`nice`, 0–19): with solvers on every core the API and the workers' lease renewals still get the CPU at once. Each solver process also starts a scheduler session of its own and sets that session's autogroup to the same nice, since on Linux with autogroups a nice counts only within its session (`worker.runner.lower_priority`). Figures in `app/README.md` (load). |
| `WOUNDSIM_WARM_SOLVER` | `1` | `1`: while a worker's slot waits for work it keeps its next solver process started, with the solver's libraries loaded (numba, the kernels' cache, VTK, h5py, matplotlib: 2.5 s of a fresh process, `worker.runner`), so a case claimed then starts at once; the process holds ~0.3 GB while it waits. `0`: each case's process is started when the case is claimed. |
| `WOUNDSIM_POLL_S` | `1.0` | how often an idle worker looks for work. |
| `WOUNDSIM_LOG_LEVEL` | `INFO` | log level of `woundsim serve` and the workers. |
| `WOUNDSIM_NUMBA_CACHE` | `~/.cache/woundsim-numba` | where the solver processes keep numba's compiled kernels (a folder per hash of the kernel sources, their folder and their files' times and sizes); read by `solver/kernels/__init__.py`, which the solver, a pure library, reads itself. Must be writable: a process that compiles the kernels itself gives round-off-different results (`solver/kernels/warmup.py`). |
| `WOUNDSIM_KERNEL_WARMUP` | `1` | `0` stops the solver compiling its kernels in a warm-up child on a cold cache (`solver/kernels/warmup.py`); read by the solver itself. |
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping


# every environment variable the service reads (the deployment test holds docker-compose.yml to this list)
ENVIRONMENT = ("DATABASE_URL", "WOUNDSIM_DATA_DIR", "WOUNDSIM_TOKENS", "WOUNDSIM_MAX_ELEMENTS", "WOUNDSIM_LEASE_S",
               "WOUNDSIM_MAX_ATTEMPTS", "WOUNDSIM_EXECUTOR", "WOUNDSIM_THREADS", "WOUNDSIM_SOLVER_NICE",
               "WOUNDSIM_WARM_SOLVER", "WOUNDSIM_POLL_S", "WOUNDSIM_LOG_LEVEL",
               # read by the solver (a pure library, no app imports), listed so deployments may set them
               "WOUNDSIM_NUMBA_CACHE", "WOUNDSIM_KERNEL_WARMUP")


def _get(env: Mapping[str, str], name: str) -> str | None:
    assert name in ENVIRONMENT, name
    value = env.get(name)
    return None if value is None or not value.strip() else value.strip()


def log_level(env: Mapping[str, str] | None = None) -> str:
    return (_get(os.environ if env is None else env, "WOUNDSIM_LOG_LEVEL") or "INFO").upper()


class SettingsError(ValueError):
    """An environment variable holds a value the service cannot use."""


def _parse_tokens(raw: str | None) -> dict[str, str]:
    """`"alice:s3cret,bob:t0k"` or `"s3cret,t0k"` → {token: owner name}."""
    tokens: dict[str, str] = {}
    if not raw or not raw.strip():
        return tokens
    for item in raw.split(","):
        item = item.strip()
        if not item:
            continue
        if ":" in item:
            name, token = (s.strip() for s in item.split(":", 1))
            if not name or not token:
                raise SettingsError(f"WOUNDSIM_TOKENS: entry {item!r} must be 'name:token'")
        else:
            token = item
            name = "token-" + hashlib.sha256(token.encode()).hexdigest()[:8]
        if len(token) < 8:
            raise SettingsError(f"WOUNDSIM_TOKENS: the token of {name!r} is shorter than 8 characters")
        if token in tokens:
            raise SettingsError(f"WOUNDSIM_TOKENS: a token appears twice (owners {tokens[token]!r}, {name!r})")
        tokens[token] = name
    return tokens


def _number(env: Mapping[str, str], name: str, default, kind, minimum):
    raw = _get(env, name)
    if raw is None:
        return default
    try:
        value = kind(raw)
    except ValueError:
        raise SettingsError(f"{name}={raw!r} is not a valid {kind.__name__}") from None
    if value < minimum:
        raise SettingsError(f"{name}={raw!r} must be at least {minimum}")
    return value


def _switch(env: Mapping[str, str], name: str, default: bool) -> bool:
    raw = _get(env, name)
    if raw is None:
        return default
    if raw not in ("0", "1"):
        raise SettingsError(f"{name}={raw!r} must be 0 or 1")
    return raw == "1"


@dataclass(frozen=True)
class Settings:
    data_dir: Path
    database_url: str
    tokens: dict[str, str] = field(default_factory=dict)   # token → owner name
    max_elements: int = 3_000_000
    lease_s: float = 30.0
    max_attempts: int = 3
    executor: str = "solver.run:run_case"
    threads: int | None = None
    solver_nice: int = 10
    warm_solver: bool = True
    poll_s: float = 1.0

    @property
    def results_dir(self) -> Path:
        return self.data_dir / "jobs"

    @property
    def auth_enabled(self) -> bool:
        return bool(self.tokens)

    @property
    def is_sqlite(self) -> bool:
        return self.database_url.startswith("sqlite")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None, *, data_dir: str | Path | None = None) -> "Settings":
        env = os.environ if env is None else env
        data = Path(data_dir if data_dir is not None else _get(env, "WOUNDSIM_DATA_DIR") or "./data").resolve()
        url = _get(env, "DATABASE_URL") or f"sqlite:///{data / 'woundsim.db'}"
        if url.startswith("postgresql://") or url.startswith("postgres://"):
            url = "postgresql+psycopg://" + url.split("://", 1)[1]
        executor = _get(env, "WOUNDSIM_EXECUTOR") or "solver.run:run_case"
        if ":" not in executor:
            raise SettingsError(f"WOUNDSIM_EXECUTOR={executor!r} must be 'module:function'")
        return cls(
            data_dir=data, database_url=url, tokens=_parse_tokens(_get(env, "WOUNDSIM_TOKENS")),
            max_elements=_number(env, "WOUNDSIM_MAX_ELEMENTS", 3_000_000, int, 1),
            lease_s=_number(env, "WOUNDSIM_LEASE_S", 30.0, float, 0.5),
            max_attempts=_number(env, "WOUNDSIM_MAX_ATTEMPTS", 3, int, 1),
            executor=executor,
            threads=_number(env, "WOUNDSIM_THREADS", None, int, 1),
            solver_nice=_number(env, "WOUNDSIM_SOLVER_NICE", 10, int, 0),
            warm_solver=_switch(env, "WOUNDSIM_WARM_SOLVER", True),
            poll_s=_number(env, "WOUNDSIM_POLL_S", 1.0, float, 0.01),
        )
