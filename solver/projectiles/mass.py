"""Mass, centre of mass and inertia tensor of a meshed projectile, integrated over its hexes.

Integration: per element, ∫ρ[1, x, x⊗x] dV over the trilinear map with 3×3×3 Gauss points.
Why 3 and not 2 points per direction: x is of degree ≤ 1 and det J of degree ≤ 2 in each
parent coordinate, so ρ·det J (mass) and ρ·x·det J (first moment) are of degree ≤ 3, which
2-point Gauss integrates exactly, but ρ·x⊗x·det J is of degree ≤ 4 and needs 3 points (exact
to degree 5). 2×2×2 is exact for the second moment only for parallelepipeds (constant J); on
the 7N6 O-grid it errs by ~2e-7 relative, so it would do in practice, but 3×3×3 costs little
on projectile-sized meshes and is exact for any trilinear hex (tested against 4×4×4).
Densities are constant per region.

Half and quarter models: the mesh holds the y ≥ 0 half (mirror plane y = 0) or the x, y ≥ 0
quarter (planes x = 0 and y = 0) of a body symmetric about those planes. The full body is the
union of the piece and its mirror images R_k (diagonal ±1 matrices), so
    m = n·m_piece,   S = Σ R_k S_piece,   J = Σ R_k J_piece R_kᵀ      (J = ∫ρ x⊗x dV)
i.e. mass ×2 / ×4, the moments odd in a mirrored coordinate cancel (CoM on the planes,
products of inertia I_xy, I_yz (half) and I_xz too (quarter) vanish) and the even ones
multiply by 2 / 4. The inertia about the CoM is then I = tr(C)·1 − C with C = J − m c⊗c.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solver.mesh import HexMesh

_G3 = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5.0, 8.0, 5.0]) / 9.0)
_PARENT = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                    [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)  # VTK hex order
MIRRORS = {
    "full": [np.ones(3)],
    "half": [np.ones(3), np.array([1.0, -1.0, 1.0])],
    "quarter": [np.ones(3), np.array([1.0, -1.0, 1.0]), np.array([-1.0, 1.0, 1.0]),
                np.array([-1.0, -1.0, 1.0])],
}


@dataclass(frozen=True)
class MassProperties:
    """Full-body mass properties in the projectile frame (nose tip at z = 0, axis z)."""
    mass: float                       # [kg]
    center_of_mass: np.ndarray        # (3,) [m]
    inertia: np.ndarray               # (3, 3) about the centre of mass [kg m²]
    region_masses: dict[str, float] = field(default_factory=dict)

    @property
    def axial_inertia(self) -> float:
        return float(self.inertia[2, 2])

    @property
    def transverse_inertia(self) -> float:
        return float(0.5 * (self.inertia[0, 0] + self.inertia[1, 1]))

    def public(self) -> dict:
        """Edge units (g, mm, g·mm²) for the API/CLI."""
        return {"mass_g": self.mass * 1e3, "center_of_mass_mm": (self.center_of_mass * 1e3).tolist(),
                "inertia_g_mm2": (self.inertia * 1e9).tolist(),
                "region_masses_g": {k: v * 1e3 for k, v in self.region_masses.items()}}


def _gauss_rule(order: int):
    if order == 3:
        pts, wts = _G3
    else:
        pts, wts = np.polynomial.legendre.leggauss(order)
    xi = np.stack(np.meshgrid(pts, pts, pts, indexing="ij"), axis=-1).reshape(-1, 3)
    w = np.einsum("i,j,k->ijk", wts, wts, wts).ravel()
    n = np.prod(1.0 + xi[:, None, :] * _PARENT[None], axis=-1) / 8.0                # (q, 8)
    dn = np.empty(n.shape + (3,))
    for d in range(3):
        others = [e for e in range(3) if e != d]
        dn[..., d] = _PARENT[None, :, d] * np.prod(1.0 + xi[:, None, others] * _PARENT[None][..., others],
                                                 axis=-1) / 8.0
    return n, dn, w


def element_moments(mesh: HexMesh, order: int = 3):
    """Per element: volume V, ∫x dV (ne, 3) and ∫x⊗x dV (ne, 3, 3), by order³ Gauss points."""
    n, dn, w = _gauss_rule(order)
    x = mesh.nodes[mesh.elements]                                   # (ne, 8, 3)
    xq = np.einsum("qa,eai->eqi", n, x)                             # (ne, q, 3)
    jac = np.einsum("qad,eai->eqid", dn, x)                         # (ne, q, 3, 3)
    wdet = np.linalg.det(jac) * w                                   # (ne, q)
    vol = wdet.sum(axis=1)
    first = np.einsum("eq,eqi->ei", wdet, xq)
    second = np.einsum("eq,eqi,eqj->eij", wdet, xq, xq)
    return vol, first, second


def mass_properties(mesh: HexMesh, region_densities: dict[str, float], symmetry: str = "full",
                    order: int = 3) -> MassProperties:
    """Full-body mass, CoM and inertia about the CoM of a (possibly half/quarter) mesh.

    ``region_densities``: region name -> ρ [kg/m³]; every region of the mesh needs one.
    """
    if symmetry not in MIRRORS:
        raise ValueError(f"symmetry must be one of {tuple(MIRRORS)}, got {symmetry!r}")
    missing = [r for r in mesh.region_names if r not in region_densities]
    if missing:
        raise ValueError(f"no density for region(s) {missing}")
    rho = np.array([region_densities[r] for r in mesh.region_names])[mesh.element_region]
    vol, first, second = element_moments(mesh, order)
    m_piece = rho @ vol
    s_piece = rho @ first
    j_piece = np.einsum("e,eij->ij", rho, second)
    mirrors = MIRRORS[symmetry]
    m = len(mirrors) * m_piece
    s = sum(r * s_piece for r in mirrors)
    j = sum(np.outer(r, r) * j_piece for r in mirrors)              # R J Rᵀ for diagonal R
    c = s / m
    cov = j - m * np.outer(c, c)
    inertia = np.trace(cov) * np.eye(3) - cov
    region_masses = {name: float(len(mirrors) * (rho * vol)[mesh.element_region == i].sum())
                     for i, name in enumerate(mesh.region_names)}
    return MassProperties(float(m), c, inertia, region_masses)
