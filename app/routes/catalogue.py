"""The projectile library and cost estimates."""
from __future__ import annotations

from fastapi import APIRouter, Depends

from solver.reference.projectiles import CATALOGUE
from solver.scene import Scene

from app import estimates
from app.auth import current_owner
from app.problems import Problem
from app.routes.processes import reject_non_finite

router = APIRouter(tags=["catalogue"])


@router.get("/bullets", summary="the projectile library (mm, g)")
def list_bullets(owner: str = Depends(current_owner)) -> dict:
    return {"bullets": [p.public() for p in CATALOGUE.values()]}


@router.get("/bullets/{bullet_id}", summary="one library projectile")
def get_bullet(bullet_id: str, owner: str = Depends(current_owner)) -> dict:
    if bullet_id not in CATALOGUE:
        raise Problem(404, "no such bullet", f"there is no projectile {bullet_id!r}; see /bullets")
    return CATALOGUE[bullet_id].public()


@router.post("/estimates", summary="predicted wall time and element count of a scene at each accuracy preset",
             description="Body: a scene (the same fields as the execution request's `inputs`). Nothing is queued.")
def post_estimate(scene: Scene, owner: str = Depends(current_owner)) -> dict:
    reject_non_finite(scene, prefix=())
    return estimates.estimate(scene)
