"""OGC API – Processes: the process list, its description, and execution (job submission)."""
from __future__ import annotations

import copy
import functools
import hashlib
import json
import math
from typing import Any

from fastapi import APIRouter, Depends, Header, Response
from sqlalchemy import Engine

from solver.scene import MeshFileProjectile, Scene

from app import estimates, queue
from app.auth import current_owner
from app.deps import get_engine, get_settings
from app.problems import T_IDEMPOTENCY, T_NO_SUCH_PROCESS, T_TOO_LARGE, Problem, invalid
from app.schemas import PROCESS_ID, Execute, StatusInfo, status_info
from app.settings import Settings

router = APIRouter(tags=["processes"])

OUTPUTS = {
    "summary": {"title": "headline numbers and histories", "schema": {"type": "object",
                                                                      "contentMediaType": "application/json"}},
    "result": {"title": "temporal VTKHDF result (ParaView ≥ 5.12)",
               "schema": {"type": "string", "contentMediaType": "application/x-hdf5"}},
    "surfaces": {"title": "surfaces and sections for the browser (.vtp) with web/manifest.json",
                 "schema": {"type": "string", "contentMediaType": "application/xml"}},
    "plots": {"title": "plots as PNG and SVG", "schema": {"type": "string", "contentMediaType": "image/png"}},
}


def _inline_refs(node: Any, defs: dict) -> Any:
    if isinstance(node, dict):
        if "$ref" in node and node["$ref"].startswith("#/$defs/"):
            target = copy.deepcopy(defs[node["$ref"].rsplit("/", 1)[1]])
            rest = {k: v for k, v in node.items() if k != "$ref"}
            return _inline_refs({**target, **rest}, defs)
        return {k: _inline_refs(v, defs) for k, v in node.items() if k != "$defs"}
    if isinstance(node, list):
        return [_inline_refs(v, defs) for v in node]
    return node


def _summary() -> dict:
    return {
        "id": PROCESS_ID, "version": _solver_version(), "title": "bullet penetrating a ballistic gelatin block",
        "description": "3D explicit finite-element simulation of a projectile penetrating ballistic gelatin: "
                       "depth of penetration, velocity and energy histories, wound channel and stressed zone.",
        "jobControlOptions": ["async-execute", "dismiss"],
        "outputTransmission": ["reference"],
        "links": [{"href": f"/processes/{PROCESS_ID}", "rel": "self", "type": "application/json",
                   "title": "process description"},
                  {"href": f"/processes/{PROCESS_ID}/execution",
                   "rel": "http://www.opengis.net/def/rel/ogc/1.0/execute", "type": "application/json",
                   "title": "execute (POST)"}],
    }


def _solver_version() -> str:
    from solver import __version__
    return __version__


@functools.cache
def _description() -> dict:
    schema = Scene.model_json_schema()
    defs = schema.get("$defs", {})
    required = set(schema.get("required", ()))
    inputs = {}
    for name, prop in schema["properties"].items():
        inline = _inline_refs(prop, defs)
        inputs[name] = {"title": inline.get("title", name), "description": inline.get("description", ""),
                        "schema": inline, "minOccurs": 1 if name in required else 0, "maxOccurs": 1}
    return {**_summary(), "inputs": inputs, "outputs": OUTPUTS, "sceneSchema": schema}


def _require_process(process_id: str) -> None:
    if process_id != PROCESS_ID:
        raise Problem(404, "no such process", f"there is no process {process_id!r}; see /processes",
                      type=T_NO_SUCH_PROCESS)


@router.get("/processes", summary="the processes this service runs")
def list_processes(owner: str = Depends(current_owner)) -> dict:
    return {"processes": [_summary()],
            "links": [{"href": "/processes", "rel": "self", "type": "application/json"}]}


@router.get("/processes/{process_id}", summary="a process with its inputs (the scene schema) and outputs")
def describe_process(process_id: str, owner: str = Depends(current_owner)) -> dict:
    _require_process(process_id)
    return _description()


def request_hash(scene: Scene) -> str:
    canonical = json.dumps(scene.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def _non_finite(value: Any, path: tuple[str, ...]):
    if isinstance(value, float) and not math.isfinite(value):
        yield path
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _non_finite(v, path + (str(k),))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _non_finite(v, path + (str(i),))


def reject_non_finite(scene: Scene, prefix: tuple[str, ...] = ("inputs",)) -> None:
    """JSON parsers accept NaN and Infinity; fields without bounds would let them through to the solver."""
    bad = [".".join(p) for p in _non_finite(scene.model_dump(mode="python"), prefix)]
    if bad:
        raise invalid([{"field": f, "message": "must be a finite number", "type": "finite_number", "in": "body"}
                       for f in bad])


def check_service_limits(scene: Scene, estimate: dict, settings: Settings) -> None:
    """Refuse a case the service will not run: a server-side mesh path, or too many elements."""
    if isinstance(scene.projectile, MeshFileProjectile):
        raise invalid([{"field": "inputs.projectile.type", "type": "not_allowed", "in": "body",
                        "message": "mesh_file projectiles read a path on the server and are not accepted by the web "
                                   "service; use a library, sphere or revolved projectile"}])
    presets = estimate.get("presets") or {}
    chosen = presets.get(scene.preset) or {}
    elements = int(chosen.get("elements") or 0)
    limit = settings.max_elements
    if elements > limit:
        fits = [f"'{n}' ({int(p.get('elements', 0)):,})" for n, p in presets.items()
                if int(p.get("elements") or 0) <= limit]
        hint = f"; presets within the limit: {', '.join(fits)}" if fits else "; make the block smaller"
        msg = (f"the case needs about {elements:,} elements at preset '{scene.preset}', above this service's limit "
               f"of {limit:,} (WOUNDSIM_MAX_ELEMENTS){hint}")
        raise Problem(422, "case too large", msg, type=T_TOO_LARGE, limit=limit, elements=elements,
                      errors=[{"field": "inputs.preset", "message": msg, "type": "too_many_elements", "in": "body"},
                              {"field": "inputs.block", "message": msg, "type": "too_many_elements", "in": "body"}])


def _check_key(key: str | None) -> str | None:
    if key is None:
        return None
    key = key.strip()
    if not (1 <= len(key) <= 200) or not key.isprintable():
        raise invalid([{"field": "Idempotency-Key", "in": "header", "type": "string_pattern_mismatch",
                        "message": "must be 1–200 printable characters (a UUID is a good choice)"}], status=400)
    return key


def _created(response: Response, job: dict, replayed: bool, prefer: str | None) -> StatusInfo:
    response.status_code = 201
    response.headers["Location"] = f"/jobs/{job['id']}"
    if prefer and "respond-async" in prefer:
        response.headers["Preference-Applied"] = "respond-async"
    if replayed:
        response.headers["Idempotent-Replayed"] = "true"
    return status_info(job)


@router.post("/processes/{process_id}/execution", status_code=201, response_model=StatusInfo,
             summary="submit a case: validates the scene, queues it, answers 201 + Location",
             responses={201: {"headers": {"Location": {"description": "/jobs/{jobID}",
                                                        "schema": {"type": "string"}}}},
                        422: {"description": "invalid scene or case too large (problem+json naming the field)"}})
def execute(process_id: str, body: Execute, response: Response, owner: str = Depends(current_owner),
            engine: Engine = Depends(get_engine), settings: Settings = Depends(get_settings),
            idempotency_key: str | None = Header(None, alias="Idempotency-Key",
                                                 description="retrying with the same key returns the same job"),
            prefer: str | None = Header(None, alias="Prefer")) -> StatusInfo:
    _require_process(process_id)
    key = _check_key(idempotency_key)
    scene = body.inputs
    digest = request_hash(scene)
    if key is not None:
        existing = queue.find_idempotent(engine, owner, key)
        if existing is not None:
            if existing["request_hash"] != digest:
                raise _key_reused(existing)
            return _created(response, existing, True, prefer)
    reject_non_finite(scene)
    estimate = estimates.estimate(scene)
    check_service_limits(scene, estimate, settings)
    try:
        job, created = queue.submit(engine, process_id=PROCESS_ID, owner=owner, inputs=scene.model_dump(mode="json"),
                                    estimate=estimate, max_attempts=settings.max_attempts, idempotency_key=key,
                                    request_hash=digest)
    except queue.IdempotencyConflict as exc:
        raise _key_reused(exc.job) from None
    return _created(response, job, not created, prefer)


def _key_reused(job: dict) -> Problem:
    return Problem(422, "Idempotency-Key reused", "this Idempotency-Key was already used for a different case "
                   f"(job {job['id']}); use a new key for a new case", type=T_IDEMPOTENCY,
                   errors=[{"field": "Idempotency-Key", "in": "header", "type": "idempotency_key_reused",
                            "message": "already used with a different request body"}])
