"""The Scene: what a user asks to be simulated. One validated pydantic model shared by the CLI,
the REST API and the worker.

Fields are in the units users think in (mm, ms, m/s, degrees, MPa), each field name carrying
its unit; `solver.model` converts to SI at the edge. Every invalid field is reported by name with
its allowed range (`SceneError`, or pydantic's error list in the API).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from solver.presets import PRESET_NAMES
from solver.reference.materials import GELATIN_PRESETS, LIBRARY as MATERIALS
from solver.reference.projectiles import CATALOGUE, ProjectileInfo, sphere_info

SCHEMA_VERSION = 1
MAX_IMPACT_VELOCITY_M_S = 2000.0     # beyond this the gelatin model and EOS are not validated
EFFECT_NAMES = ("model_extent", "rigid_projectile", "shock_eos", "thermal_softening",
                "strain_rate", "friction", "spin", "far_field_coarsening", "time_subcycling")
FIELD_NAMES = ("displacement", "velocity", "von_mises", "pressure", "plastic_strain")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LibraryProjectile(_Strict):
    type: Literal["library"] = "library"
    id: str = Field(description="projectile id from `GET /bullets` / `woundsim bullets`")

    @field_validator("id")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in CATALOGUE:
            raise ValueError(f"unknown projectile '{v}'; allowed: {', '.join(sorted(CATALOGUE))}")
        return v


class SphereProjectile(_Strict):
    type: Literal["sphere"] = "sphere"
    diameter_mm: float = Field(gt=0.5, le=30.0, description="sphere diameter [mm], 0.5 < d ≤ 30")
    material: Literal["steel-bb", "steel-1006", "lead", "lead-flores-johnson", "copper-ofhc"] = "steel-bb"


class ProfileRegion(_Strict):
    """One axial segment of a revolved profile: radius varies linearly from start to end."""
    z_start_mm: float = Field(ge=0.0, description="segment start along the axis from the nose [mm]")
    z_end_mm: float = Field(gt=0.0, description="segment end [mm]")
    radius_start_mm: float = Field(gt=0.0, le=30.0, description="outer radius at start [mm]")
    radius_end_mm: float = Field(gt=0.0, le=30.0, description="outer radius at end [mm]")
    material: str = Field(description="material library name")

    @field_validator("material")
    @classmethod
    def _known_material(cls, v: str) -> str:
        if v not in MATERIALS:
            raise ValueError(f"unknown material '{v}'; allowed: {', '.join(sorted(MATERIALS))}")
        return v

    @model_validator(mode="after")
    def _ordered(self):
        if self.z_end_mm <= self.z_start_mm:
            raise ValueError("z_end_mm must be greater than z_start_mm")
        return self


class RevolvedProjectile(_Strict):
    """A custom body of revolution: axial segments from the nose (z = 0) to the base."""
    type: Literal["revolved"] = "revolved"
    name: str = "custom"
    regions: list[ProfileRegion] = Field(min_length=1, max_length=50)

    @model_validator(mode="after")
    def _contiguous(self):
        for a, b in zip(self.regions, self.regions[1:]):
            if abs(b.z_start_mm - a.z_end_mm) > 1e-9:
                raise ValueError("regions must be contiguous: each z_start_mm equals the previous z_end_mm")
        return self


class MeshFileProjectile(_Strict):
    """A hex mesh read with meshio; coordinates in mm unless `unit_m` says otherwise."""
    type: Literal["mesh_file"] = "mesh_file"
    path: str
    unit_m: float = Field(default=1e-3, gt=0.0, description="length of one file unit in metres")
    region_materials: dict[str, str] = Field(description="mesh region name → material library name")


Projectile = Annotated[Union[LibraryProjectile, SphereProjectile, RevolvedProjectile, MeshFileProjectile],
                       Field(discriminator="type")]


class Block(_Strict):
    length_mm: float = Field(default=300.0, ge=10.0, le=1000.0, description="along the shot line [mm]")
    width_mm: float = Field(default=150.0, ge=10.0, le=600.0, description="along x [mm]")
    height_mm: float = Field(default=150.0, ge=10.0, le=600.0, description="along y [mm]")


class Outputs(_Strict):
    fields: list[Literal["displacement", "velocity", "von_mises", "pressure", "plastic_strain"]] = \
        Field(default_factory=lambda: list(FIELD_NAMES), description="per-snapshot fields written")
    vtkhdf: bool = Field(default=True, description="temporal VTKHDF result for ParaView")
    vtp: bool = Field(default=True, description="surface and section .vtp files for the browser")
    plots: bool = Field(default=True, description="PNG and SVG plots")


class Scene(_Strict):
    schema_version: Literal[1] = SCHEMA_VERSION
    title: str = Field(default="", max_length=200)
    projectile: Projectile = Field(default_factory=lambda: LibraryProjectile(id="7n6"))
    impact_velocity_m_s: float = Field(default=918.0, gt=0.0, le=MAX_IMPACT_VELOCITY_M_S,
                                       description=f"impact speed [m/s], 0 < v ≤ {MAX_IMPACT_VELOCITY_M_S:g}")
    yaw_deg: float = Field(default=0.0, ge=0.0, le=90.0, description="initial yaw angle [deg], 0–90")
    yaw_plane_deg: float = Field(default=0.0, ge=0.0, lt=360.0,
                                 description="plane of yaw, angle about z from the x–z plane [deg]")
    spin: bool = Field(default=True, description="spin from the barrel twist (bullets only)")
    twist_mm_per_turn: float | None = Field(default=None, gt=50.0, le=1000.0,
                                            description="barrel twist [mm per turn]; default the bullet's")
    impact_offset_mm: tuple[float, float] = Field(default=(0.0, 0.0),
                                                  description="impact point (x, y) from the block face centre [mm]")
    obliquity_deg: float = Field(default=0.0, ge=0.0, le=75.0,
                                 description="angle between the shot line and the block-face normal [deg], 0–75")
    block: Block = Field(default_factory=Block)
    gelatin: Literal[tuple(GELATIN_PRESETS)] = "10pct-4C"   # type: ignore[valid-type]
    preset: Literal[PRESET_NAMES] = "standard"               # type: ignore[valid-type]
    end_time_ms: float | None = Field(default=None, gt=0.0, le=10.0,
                                      description="simulated time [ms], ≤ 10; default: until the projectile "
                                                  "stops or exits (estimated from velocity and block)")
    snapshot_times_ms: list[float] | None = Field(default=None, max_length=200,
                                                  description="times of field snapshots [ms]")
    stressed_zone_threshold_mpa: float = Field(default=0.22, gt=0.0, le=1000.0,
                                               description="von Mises stress bounding the stressed zone [MPa]; "
                                                           "default 0.22 MPa = the published gelatin card's yield "
                                                           "(onset of flow; the calibrated model flows at 0.8 MPa)")
    friction_coefficient: float = Field(default=0.0, ge=0.0, le=1.0,
                                        description="Coulomb friction projectile–gelatin, 0–1")
    effects: dict[Literal[EFFECT_NAMES], bool | str] = Field(  # type: ignore[valid-type]
        default_factory=dict,
        description="force planner decisions: e.g. {'rigid_projectile': false, 'model_extent': 'full'}")
    outputs: Outputs = Field(default_factory=Outputs)

    @field_validator("projectile", mode="before")
    @classmethod
    def _shorthand(cls, v):
        if isinstance(v, str):
            return {"type": "library", "id": v}
        return v

    @field_validator("snapshot_times_ms")
    @classmethod
    def _snapshots_sorted(cls, v):
        if v is not None:
            if any(t < 0.0 or t > 10.0 for t in v):
                raise ValueError("snapshot times must lie in [0, 10] ms")
            if any(b <= a for a, b in zip(v, v[1:])):
                raise ValueError("snapshot times must be strictly increasing")
        return v

    @field_validator("effects")
    @classmethod
    def _effect_values(cls, v):
        for k, val in v.items():
            if k == "model_extent":
                if val not in ("full", "half", "quarter"):
                    raise ValueError("effects.model_extent must be 'full', 'half' or 'quarter'")
            elif not isinstance(val, bool):
                raise ValueError(f"effects.{k} must be true or false")
        return v

    @model_validator(mode="after")
    def _fits_in_block(self):
        info = self.projectile_info()
        d_mm = info.diameter * 1e3
        b = self.block
        if min(b.width_mm, b.height_mm) < 2.0 * d_mm:
            raise ValueError(f"block.width_mm and block.height_mm must be at least twice the projectile "
                             f"diameter ({2 * d_mm:.3g} mm)")
        if b.length_mm < info.length * 1e3:
            raise ValueError(f"block.length_mm must be at least the projectile length ({info.length * 1e3:.3g} mm)")
        ox, oy = self.impact_offset_mm
        if abs(ox) > b.width_mm / 2 - d_mm or abs(oy) > b.height_mm / 2 - d_mm:
            raise ValueError("impact_offset_mm must keep the projectile one diameter inside the block face "
                             f"(|x| ≤ {b.width_mm / 2 - d_mm:.3g} mm, |y| ≤ {b.height_mm / 2 - d_mm:.3g} mm)")
        return self

    # ---- derived, SI -------------------------------------------------------------------
    def projectile_info(self) -> ProjectileInfo:
        p = self.projectile
        if isinstance(p, LibraryProjectile):
            return CATALOGUE[p.id]
        if isinstance(p, SphereProjectile):
            return sphere_info(p.diameter_mm * 1e-3, p.material, MATERIALS[p.material].density)
        if isinstance(p, RevolvedProjectile):
            import math
            r = max(max(s.radius_start_mm, s.radius_end_mm) for s in p.regions) * 1e-3
            length = (p.regions[-1].z_end_mm - p.regions[0].z_start_mm) * 1e-3
            mass = sum(MATERIALS[s.material].density * math.pi * (s.z_end_mm - s.z_start_mm) * 1e-3 / 3.0
                       * ((s.radius_start_mm * 1e-3) ** 2 + s.radius_start_mm * s.radius_end_mm * 1e-6
                          + (s.radius_end_mm * 1e-3) ** 2) for s in p.regions)
            return ProjectileInfo(id="revolved", name=p.name, kind="bullet", diameter=2 * r, length=length,
                                  mass=mass, twist=None, axisymmetric=True,
                                  materials=tuple(sorted({s.material for s in p.regions})),
                                  description="custom revolved profile")
        # a mesh file's extent is known only once it is read; a conservative placeholder for checks
        return ProjectileInfo(id="mesh_file", name=p.path, kind="bullet", diameter=1e-3, length=1e-3,
                              mass=0.0, twist=None, axisymmetric=False,
                              materials=tuple(sorted(set(p.region_materials.values()))),
                              description="hex mesh from file")

    def to_json(self) -> str:
        return self.model_dump_json(indent=2)


class SceneError(ValueError):
    """A scene file that does not validate; the message lists every bad field with its rule."""

    def __init__(self, errors: list[dict]):
        self.errors = errors
        lines = [f"  {e['field']}: {e['message']}" for e in errors]
        super().__init__("invalid scene:\n" + "\n".join(lines))


def describe_validation_error(exc: ValidationError) -> list[dict]:
    """pydantic errors → [{field, message}] with dotted field names (shared by CLI and API)."""
    out = []
    for e in exc.errors(include_url=False):
        loc = [str(p) for p in e.get("loc", ()) if p not in ("library", "sphere", "revolved", "mesh_file")]
        out.append({"field": ".".join(loc) or "(scene)", "message": e.get("msg", "invalid"),
                    "type": e.get("type", "value_error")})
    return out


def parse_scene(data: dict) -> Scene:
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        raise SceneError(describe_validation_error(exc)) from None


def load_scene(path: str | Path) -> Scene:
    """Read a scene from YAML (.yaml/.yml) or JSON."""
    path = Path(path)
    text = path.read_text()
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml
        data = yaml.safe_load(text)
    else:
        data = json.loads(text)
    if not isinstance(data, dict):
        raise SceneError([{"field": "(scene)", "message": "the file must hold a mapping of scene fields"}])
    return parse_scene(data)
