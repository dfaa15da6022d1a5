"""2-D profile drawings of the projectiles for the browser form (served with ``GET /bullets``).

Pure Python (no numpy, no numba). Coordinates in mm in the projectile frame: z along the axis
(nose tip at 0, body at z < 0), r ≥ 0 the radius; a drawing mirrors the polygons to −r.
"""
from __future__ import annotations

import math

from .library import library_body
from .profile import RevolvedBody, SphereBody

Point = tuple[float, float]


def body_outline(body: RevolvedBody | SphereBody, samples: int = 16) -> dict[str, list[list[Point]]]:
    """Closed polygons (z_mm, r_mm) of each region (part) of the upper half-section.

    Consecutive segments in which a layer keeps the same part are joined into one polygon;
    curved boundaries get ``samples`` points per segment, straight ones their end points.
    """
    if isinstance(body, SphereBody):
        r = body.radius * 1e3
        arc = [(-r + r * math.cos(math.pi * i / (2 * samples)), r * math.sin(math.pi * i / (2 * samples)))
               for i in range(2 * samples + 1)]
        return {body.part: [arc]}
    out: dict[str, list[list[Point]]] = {}
    segs = body.segments
    n_layers = len(segs[0].layers)
    for k in range(n_layers):
        i = 0
        while i < len(segs):
            part = segs[i].layers[k].part
            j = i
            while j + 1 < len(segs) and segs[j + 1].layers[k].part == part:
                j += 1
            if part is not None:
                outer = _boundary(segs[i:j + 1], k, samples)
                inner = _boundary(segs[i:j + 1], k - 1, samples)
                out.setdefault(part, []).append(outer + inner[::-1])
            i = j + 1
    return out


def _boundary(segs, k: int, samples: int) -> list[Point]:
    pts: list[Point] = []
    for seg in segs:
        n = samples if k >= 0 and seg.is_curved(k) else 1
        for s in range(0 if not pts else 1, n + 1):
            z = seg.z0 + (seg.z1 - seg.z0) * s / n
            pts.append((round(z * 1e3, 4), round(seg.radius(k, z) * 1e3, 4)))
    return pts


def projectile_outline(projectile_id: str, samples: int = 16) -> dict[str, list[list[Point]]]:
    """Region -> closed (z_mm, r_mm) polygons of a library projectile (see :func:`body_outline`)."""
    return body_outline(library_body(projectile_id), samples)


def svg_path(polygons: list[list[Point]], mirror: bool = True) -> str:
    """SVG path data of closed polygons, x = z_mm and y = −r_mm (SVG y points down), plus the
    mirror image below the axis when ``mirror``. Wrap in a viewBox in mm."""
    parts = []
    for poly in polygons:
        for sign in ((-1.0, 1.0) if mirror else (-1.0,)):
            pts = [(z, sign * r) for z, r in poly]
            parts.append("M " + " L ".join(f"{z:.4g},{y:.4g}" for z, y in pts) + " Z")
    return " ".join(parts)


def outline_svg_paths(projectile_id: str) -> dict[str, str]:
    """Region -> SVG path data (both halves) of a library projectile."""
    return {region: svg_path(polys) for region, polys in projectile_outline(projectile_id).items()}
