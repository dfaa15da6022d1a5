"""Cost estimates of a scene, from `solver.estimate.estimate_scene` (pure Python; never numba)."""
from __future__ import annotations

from solver.scene import Scene

from app.problems import T_INVALID, T_UNAVAILABLE, Problem


def estimate(scene: Scene) -> dict:
    """{"presets": {name: {"elements", "nodes", "steps", "predicted_wall_s", "element_size_mm"}},
    "chosen": name, "effects": [...], "cost_model": {...}}"""
    try:
        from solver.estimate import estimate_scene
    except ImportError:
        raise Problem(503, "estimator unavailable", "this installation has no cost model (solver.estimate)",
                      type=T_UNAVAILABLE) from None
    from solver.errors import CaseError
    try:
        return estimate_scene(scene)
    except CaseError as exc:
        raise Problem(422, "case cannot be estimated", str(exc), type=T_INVALID,
                      errors=[{"field": "inputs", "message": str(exc), "type": "case_error", "in": "body"}]) from None
