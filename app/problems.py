"""Every error leaves the API as `application/problem+json` (RFC 9457); no traceback reaches a client.

Validation problems carry an `errors` member: `[{"field": "inputs.block.width_mm", "message": ..., "type": ...,
"in": "body"}]`, the field dotted as in the request (scene errors named by `solver.scene.describe_validation_error`).
"""
from __future__ import annotations

import functools
import logging
import re
import uuid
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from sqlalchemy.exc import OperationalError, SQLAlchemyError
from starlette.exceptions import HTTPException as StarletteHTTPException

from solver.scene import describe_validation_error

log = logging.getLogger("woundsim.api")

PROBLEM_JSON = "application/problem+json"
OGC = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/"
T_INVALID = "urn:woundsim:problem:invalid-input"
T_TOO_LARGE = "urn:woundsim:problem:case-too-large"
T_IDEMPOTENCY = "urn:woundsim:problem:idempotency-key-reused"
T_UNAVAILABLE = "urn:woundsim:problem:service-unavailable"
T_NO_SUCH_JOB = OGC + "no-such-job"
T_NO_SUCH_PROCESS = OGC + "no-such-process"
T_RESULT_NOT_READY = OGC + "result-not-ready"


class Problem(Exception):
    def __init__(self, status: int, title: str, detail: str | None = None, *, type: str = "about:blank",
                 errors: list[dict] | None = None, headers: dict[str, str] | None = None, **extra: Any):
        super().__init__(detail or title)
        self.status, self.title, self.detail, self.type = status, title, detail, type
        self.errors, self.headers, self.extra = errors, headers, extra


def problem_response(request: Request | None, status: int, title: str, detail: str | None = None, *,
                     type: str = "about:blank", errors: list[dict] | None = None,
                     headers: dict[str, str] | None = None, **extra: Any) -> JSONResponse:
    body: dict[str, Any] = {"type": type, "title": title, "status": status}
    if detail:
        body["detail"] = detail
    if request is not None:
        body["instance"] = request.url.path
    if errors is not None:
        body["errors"] = errors
    body.update(extra)
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


class _Errors:
    """Duck-types a pydantic ValidationError for describe_validation_error."""

    def __init__(self, errors: list[dict]):
        self._errors = errors

    def errors(self, include_url: bool = False) -> list[dict]:
        return self._errors


@functools.cache
def _scene_fields() -> frozenset[str]:
    """Dotted names of the scene's fields, nested models one level down (`block.width_mm`)."""
    from pydantic import BaseModel
    from solver.scene import Scene
    names = set()
    for name, f in Scene.model_fields.items():
        names.add(name)
        if isinstance(f.annotation, type) and issubclass(f.annotation, BaseModel):
            names.update(f"{name}.{sub}" for sub in f.annotation.model_fields)
    return frozenset(names)


_FIELD_TOKEN = re.compile(r"(?<![\w.])[a-z][a-z0-9_]*(?:\.[a-z][a-z0-9_]*)*")


def name_scene_fields(errors: list[dict]) -> list[dict]:
    """A rule on the whole scene (`block.width_mm and block.height_mm must be at least twice the projectile
    diameter (11.2 mm)`) is reported by pydantic on the scene itself; give it to each field its message names,
    so `errors[].field` says which input to change. Only names with an underscore count (`block` alone is
    also an ordinary word)."""
    out = []
    for e in errors:
        field = e.get("field", "")
        if field in ("inputs", "(scene)") and e.get("type") == "value_error":
            prefix = "inputs." if field == "inputs" else ""
            named = [t for t in dict.fromkeys(_FIELD_TOKEN.findall(str(e.get("message", ""))))
                     if "_" in t and t in _scene_fields()]
            if named:
                out.extend({**e, "field": prefix + t} for t in named)
                continue
        out.append(e)
    return out


def field_errors(raw: list[dict]) -> list[dict]:
    """FastAPI's error list (loc starts with body/query/path/header) → [{field, message, type, in}]."""
    where, stripped = [], []
    for e in raw:
        loc = tuple(e.get("loc", ()))
        source = loc[0] if loc and loc[0] in ("body", "query", "path", "header", "cookie") else "body"
        where.append(source)
        stripped.append({**e, "loc": loc[1:] if loc and loc[0] == source else loc})
    out = describe_validation_error(_Errors(stripped))
    for item, source in zip(out, where):
        item["in"] = source
    return name_scene_fields(out)


def invalid(errors: list[dict], detail: str | None = None, status: int = 422) -> Problem:
    fields = ", ".join(dict.fromkeys(e["field"] for e in errors))
    return Problem(status, "invalid request", detail or f"invalid value in: {fields}", type=T_INVALID, errors=errors)


def _render(request: Request, exc: Problem) -> JSONResponse:
    return problem_response(request, exc.status, exc.title, exc.detail, type=exc.type, errors=exc.errors,
                            headers=exc.headers, **exc.extra)


def install(app: FastAPI) -> None:
    @app.exception_handler(Problem)
    async def _problem(request: Request, exc: Problem):
        return _render(request, exc)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        raw = list(exc.errors())
        if any(e.get("type") == "json_invalid" for e in raw):
            return problem_response(request, 400, "malformed JSON", "the request body is not valid JSON",
                                    type=T_INVALID, errors=field_errors(raw))
        return _render(request, invalid(field_errors(raw)))

    @app.exception_handler(ValidationError)
    async def _model_validation(request: Request, exc: ValidationError):
        return _render(request, invalid(name_scene_fields(describe_validation_error(exc))))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        title = {404: "not found", 405: "method not allowed", 401: "authentication required",
                 413: "request too large"}.get(exc.status_code, "request refused")
        detail = exc.detail if isinstance(exc.detail, str) and exc.detail.lower() != title else None
        return problem_response(request, exc.status_code, title, detail, headers=getattr(exc, "headers", None))

    @app.exception_handler(OperationalError)
    async def _db_down(request: Request, exc: OperationalError):
        log.error("database unavailable: %s", exc.__class__.__name__, exc_info=exc)
        return problem_response(request, 503, "database unavailable", "the job store did not answer in time; "
                                "retry shortly", type=T_UNAVAILABLE, headers={"Retry-After": "5"})

    @app.exception_handler(SQLAlchemyError)
    async def _db_error(request: Request, exc: SQLAlchemyError):
        ref = uuid.uuid4().hex[:12]
        log.error("database error (ref %s)", ref, exc_info=exc)
        return problem_response(request, 500, "internal error", f"the server failed (reference {ref})")

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception):
        ref = uuid.uuid4().hex[:12]
        log.error("unhandled error (ref %s) on %s %s", ref, request.method, request.url.path, exc_info=exc)
        return problem_response(request, 500, "internal error", f"the server failed (reference {ref})")
