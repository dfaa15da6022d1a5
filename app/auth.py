"""Bearer tokens from WOUNDSIM_TOKENS; each token's owner sees only its own jobs.

With no tokens configured every caller is the anonymous owner "" (and `woundsim serve` binds to
loopback only, see worker.cli).
"""
from __future__ import annotations

import hmac

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from app.problems import Problem

bearer = HTTPBearer(auto_error=False, description="a token from WOUNDSIM_TOKENS (only when it is set)")
ANONYMOUS = ""


async def current_owner(request: Request, creds: HTTPAuthorizationCredentials | None = Depends(bearer)) -> str:
    tokens: dict[str, str] = request.app.state.settings.tokens
    if not tokens:
        return ANONYMOUS
    if creds is None or not creds.credentials:
        raise Problem(401, "authentication required", "send 'Authorization: Bearer <token>'",
                      headers={"WWW-Authenticate": 'Bearer realm="woundsim"'})
    given = creds.credentials.encode()
    owner = None
    for token, name in tokens.items():          # compare with every token: no early exit to time
        if hmac.compare_digest(token.encode(), given):
            owner = name
    if owner is None:
        raise Problem(401, "invalid token", "the bearer token is not known to this service",
                      headers={"WWW-Authenticate": 'Bearer realm="woundsim", error="invalid_token"'})
    return owner
