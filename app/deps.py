"""Request dependencies: the engine, the settings, and a job the caller may see."""
from __future__ import annotations

from fastapi import Depends, Path, Request
from sqlalchemy import Engine
from starlette.concurrency import run_in_threadpool

from app import queue
from app.auth import current_owner
from app.problems import T_NO_SUCH_JOB, Problem
from app.settings import Settings

JOB_ID = Path(description="job id (a UUID)", max_length=36, pattern=r"^[0-9a-fA-F-]{1,36}$")


async def get_engine(request: Request) -> Engine:
    return request.app.state.engine


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def find_owned_job(engine: Engine, job_id: str, owner: str) -> dict:
    """The job, or 404 for a job that does not exist *or belongs to another token* (no leak of ids).

    Blocking (a database read): call it in a worker thread, as `owned_job` does."""
    job = queue.get_job(engine, job_id.lower(), owner)
    if job is None:
        raise Problem(404, "no such job", f"there is no job {job_id}", type=T_NO_SUCH_JOB)
    return job


async def owned_job(job_id: str = JOB_ID, owner: str = Depends(current_owner),
                    engine: Engine = Depends(get_engine)) -> dict:
    return await run_in_threadpool(find_owned_job, engine, job_id, owner)
