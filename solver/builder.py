"""Model builder: a Scene (what the user asks) -> the arrays the time loop runs (SI).

    scene -> effects planner -> gelatin block mesh + projectile mesh (placed, yawed, spun)
          -> materials -> Model (validated) -> contact faces and search grids -> rigid body

The shot line is the z axis; the block face is z = 0 and the projectile starts just in front
of it. For an off-centre impact the block is shifted instead of the projectile, so that the
fine zone of the mesh stays around the shot line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.contact.faces import FaceTable, all_element_faces, concatenate, rigid_surface_faces
from solver.contact.grid import StaticGrid, build_static_grid
from solver.effects import Effects, plan_effects
from solver.estimate import gel_mesh_parameters
from solver.mesh.block import graded_block
from solver.model import ALL_DOFS, RIGID_NODE, Model, build_model
from solver.presets import PRESETS, AccuracyPreset
from solver.projectiles.build import ProjectileMesh, build_projectile
from solver.reference.materials import GELATIN_PRESETS, LIBRARY as MATERIALS, LinearEOS, Material
from solver.scene import Scene

GEL_BODY, PROJECTILE_BODY = 0, 1
SYMMETRY_TOL = 1e-9


@dataclass
class ContactSet:
    faces: FaceTable
    target_face_grid: StaticGrid
    target_node_grid: StaticGrid
    projectile_faces: np.ndarray      # face ids of the projectile surface
    projectile_nodes: np.ndarray      # projectile surface nodes (slaves against the gel)
    projectile_radius: float
    min_target_size: float            # finest gel element size (contact time-step limit)
    margin: float                     # how far around the projectile the static grids are searched
    step_fraction: float = 0.2        # projectile moves at most this fraction of a gel element per step
    friction: float = 0.0
    # contact history (solver/contact/kinematic.py solve_pairs): a penetration older than the
    # contact is not pushed out but released at release_speed; a contact lost for up to
    # memory_steps steps goes on
    release_speed: float = 5.0        # [m/s]
    memory_steps: int = 3
    # slack of the candidate lists of target faces and nodes around the near box, in projectile radii
    # (solver/contact/step.py: rebuilt when the motion since its build could use it up). Any slack gives
    # the same run to the bit; it only trades the pass over the list against its rebuilds. contact_step on
    # the 7N6 `standard` at 0.15 ms (subcycled, a rebuild every 15.8 steps at 1.0): 5.8 ms a pass with the
    # list kept and ~9.5 ms rebuilding at 1.0, 4.3 / ~10 at 0.5, 3.5 / ~9 at 0.25, 9.0 / 12.7 at 2.0, so about
    # 6.0, 5.0, 4.9 and 9.1 ms a step; the `preview` at 0.3 ms 0.90 ms a step at 1.0, 0.83 at 0.5 (session 32)
    search_slack_radii: float = 0.5
    # a projectile node pressing into a gel face is pushed along the (rigid) projectile's surface
    # normal instead of the face's (solver/contact/pairs.align_with_projectile_normals). Off: every
    # recorded result was made without it, and the 7N6's tumble at `standard` comes from the
    # tangential part it removes (README "What accuracy costs", session 30; `woundsim study moment`)
    projectile_normal: bool = False


@dataclass
class RigidSet:
    state: np.ndarray
    inv_inertia: np.ndarray
    offsets: np.ndarray
    nodes: np.ndarray
    dof_mask: np.ndarray              # (6,) 1/0: translation x y z, rotation x y z allowed


@dataclass
class CaseModel:
    scene: Scene
    effects: Effects
    preset: AccuracyPreset
    model: Model
    contact: ContactSet
    rigid: RigidSet | None
    projectile: ProjectileMesh
    projectile_node_ids: np.ndarray
    projectile_element_ids: np.ndarray
    gel_element_ids: np.ndarray
    block_length: float
    block_half_width: float
    fine_size: float
    symmetry: str
    impact_velocity: np.ndarray       # (3,) [m/s]
    spin_rate: float                  # [rad/s]
    initial_axis: np.ndarray | None = None   # (3,) the bullet's axis (nose direction) at t = 0, yaw included
    # faces on the planes where the coarsened far field meets finer columns (NodeTies.hidden_faces):
    # they look like boundary faces but are inside the block; a drawn surface leaves them out
    interface_faces: np.ndarray | None = None


def _gelatin(scene: Scene, shock_eos: bool) -> Material:
    gel = GELATIN_PRESETS[scene.gelatin]
    if shock_eos:
        return gel
    return gel.with_(name=gel.name + "-linear-eos", eos=LinearEOS(gel.bulk_modulus()))


def _rotation(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _on_symmetry_planes(face_points: np.ndarray, symmetry: str) -> np.ndarray:
    """Mask of faces (nf, 4, 3) whose four nodes lie on a symmetry plane (y = 0 for half and
    quarter models, x = 0 for quarter): cut faces, not surfaces, so they take no part in contact."""
    mask = np.zeros(face_points.shape[0], dtype=bool)
    if symmetry in ("half", "quarter"):
        mask |= np.all(np.abs(face_points[:, :, 1]) < SYMMETRY_TOL, axis=1)
    if symmetry == "quarter":
        mask |= np.all(np.abs(face_points[:, :, 0]) < SYMMETRY_TOL, axis=1)
    return mask


def build_case(scene: Scene) -> CaseModel:
    effects = plan_effects(scene)
    preset = PRESETS[scene.preset]
    symmetry = effects.model_extent
    info = scene.projectile_info()
    params = gel_mesh_parameters(scene, preset)
    gel_mesh = graded_block(**params, symmetry=symmetry, far_field_coarsening=effects.far_field_coarsening)
    ox, oy = (c * 1e-3 for c in scene.impact_offset_mm)
    gel_nodes = gel_mesh.nodes - np.array([ox, oy, 0.0])     # the shot line stays at x = y = 0

    projectile = build_projectile(scene.projectile, preset.projectile_elements_per_radius, symmetry)
    pmesh = projectile.mesh
    com = projectile.mass_properties.center_of_mass
    # orientation: obliquity tilts the shot line in the x-z plane, yaw tilts the bullet axis
    # about the centre of mass in its yaw plane
    obliquity = math.radians(scene.obliquity_deg)
    direction = np.array([math.sin(obliquity), 0.0, math.cos(obliquity)])
    R = _rotation([0, 1, 0], obliquity)
    if scene.yaw_deg > 0.0:
        phi = math.radians(scene.yaw_plane_deg)
        yaw_axis = R @ np.array([-math.sin(phi), math.cos(phi), 0.0])
        R = _rotation(yaw_axis, math.radians(scene.yaw_deg)) @ R
    p_nodes = (pmesh.nodes - com) @ R.T + com
    gap = 0.05 * params["fine_size"]          # start just in front of the block face
    shift = np.array([0.0, 0.0, -(p_nodes[:, 2].max() + gap)])
    p_nodes += shift
    com_world = com + shift

    gel_material = _gelatin(scene, effects.shock_eos)
    region_material = [MATERIALS[projectile.region_materials[r]] for r in pmesh.region_names]
    materials = [gel_material] + region_material
    n_gel_nodes = gel_nodes.shape[0]
    nodes = np.vstack([gel_nodes, p_nodes])
    elements = np.vstack([gel_mesh.elements, pmesh.elements + n_gel_nodes])
    element_material = np.concatenate([np.zeros(gel_mesh.n_elements, np.int32),
                                       1 + pmesh.element_region.astype(np.int32)])
    model = build_model(nodes, elements, element_material, materials, strain_rate=effects.strain_rate,
                        thermal_softening=effects.thermal_softening)
    # the preset's time-step safety factor (until session 29 the model kept its default 0.9 whatever the
    # preset: `reference` asks for 0.8, and the cost estimate already counted its steps at 0.8)
    model.time_step_safety = preset.time_step_safety
    if gel_mesh.ties is not None:         # gel nodes come first: mesh node ids are model node ids
        model.tie_hanging_nodes(gel_mesh.ties.slaves, gel_mesh.ties.masters, gel_mesh.ties.weights)
    is_projectile_element = model.material > 0
    projectile_element_ids = np.flatnonzero(is_projectile_element)
    gel_element_ids = np.flatnonzero(~is_projectile_element)
    projectile_node_ids = np.arange(n_gel_nodes, nodes.shape[0])

    # symmetry planes
    if symmetry in ("half", "quarter"):
        model.symmetry_plane(np.flatnonzero(np.abs(model.x0[:, 1]) < SYMMETRY_TOL), 1)
    if symmetry == "quarter":
        model.symmetry_plane(np.flatnonzero(np.abs(model.x0[:, 0]) < SYMMETRY_TOL), 0)

    # initial motion of the projectile: translation along the shot line plus spin about its axis
    speed = scene.impact_velocity_m_s
    velocity = speed * direction
    spin_rate = 0.0
    axis = R @ np.array([0.0, 0.0, 1.0])
    if effects.spin:
        twist = scene.twist_mm_per_turn * 1e-3 if scene.twist_mm_per_turn else info.twist
        spin_rate = 2.0 * math.pi * speed / twist
    omega = spin_rate * axis
    r = model.x0[projectile_node_ids] - com_world
    model.set_velocity(projectile_node_ids, velocity + np.cross(omega, r))

    # contact surfaces
    element_body = np.where(is_projectile_element, PROJECTILE_BODY, GEL_BODY)
    gel_faces = all_element_faces(model.conn[gel_element_ids], np.zeros(len(gel_element_ids), np.int32))
    gel_faces.owner = gel_element_ids[gel_faces.owner].astype(np.int32)
    gel_faces.other = np.where(gel_faces.other >= 0, gel_element_ids[np.maximum(gel_faces.other, 0)], -1).astype(np.int32)
    keep = ~_on_symmetry_planes(model.x0[gel_faces.nodes], symmetry)
    gel_faces = gel_faces.subset(keep)

    rigid = None
    if effects.rigid_projectile:
        from solver.mesh.hexmesh import HexMesh
        surface = HexMesh(model.x0, model.conn[projectile_element_ids]).boundary_faces()
        quads = surface.quads
        quads = quads[~_on_symmetry_planes(model.x0[quads], symmetry)]
        proj_faces = rigid_surface_faces(quads, PROJECTILE_BODY)
        model.alive[projectile_element_ids] = 0.0            # no stress in a rigid body
        model.constrained[projectile_node_ids] = RIGID_NODE
        rigid = _rigid_set(model, projectile_node_ids, velocity, omega, symmetry)
    else:
        proj_faces = all_element_faces(model.conn[projectile_element_ids], np.ones(len(projectile_element_ids), np.int32))
        proj_faces.owner = projectile_element_ids[proj_faces.owner].astype(np.int32)
        proj_faces.other = np.where(proj_faces.other >= 0, projectile_element_ids[np.maximum(proj_faces.other, 0)], -1).astype(np.int32)
        keep = ~_on_symmetry_planes(model.x0[proj_faces.nodes], symmetry)
        proj_faces = proj_faces.subset(keep)
    faces = concatenate([gel_faces, proj_faces])
    n_gel_faces = gel_faces.n_faces
    projectile_face_ids = np.arange(n_gel_faces, faces.n_faces, dtype=np.int64)
    surface_nodes = np.unique(proj_faces.nodes)
    d = info.diameter
    cell = max(4.0 * params["fine_size"], d)
    centres = model.x0[gel_faces.nodes].mean(axis=1)
    contact = ContactSet(
        faces=faces,
        target_face_grid=build_static_grid(centres, np.arange(n_gel_faces), cell),
        target_node_grid=build_static_grid(model.x0[:n_gel_nodes], np.arange(n_gel_nodes), cell),
        projectile_faces=projectile_face_ids, projectile_nodes=surface_nodes.astype(np.int64),
        projectile_radius=0.5 * d, min_target_size=params["fine_size"],
        margin=info.length + 2.0 * d, friction=scene.friction_coefficient if effects.friction else 0.0)
    return CaseModel(scene, effects, preset, model, contact, rigid, projectile, projectile_node_ids,
                     projectile_element_ids, gel_element_ids, params["length"],
                     0.5 * max(params["width"], params["height"]), params["fine_size"], symmetry,
                     velocity, spin_rate, initial_axis=R @ np.array([0.0, 0.0, 1.0]),
                     interface_faces=None if gel_mesh.ties is None else gel_mesh.ties.hidden_faces)


def _rigid_set(model: Model, nodes: np.ndarray, velocity, omega, symmetry: str) -> RigidSet:
    from solver.rigid.body import rigid_state
    mass = model.mass[nodes]
    x = model.x0[nodes]
    mirrors = [np.eye(3)]
    if symmetry in ("half", "quarter"):
        mirrors.append(np.diag([1.0, -1.0, 1.0]))
    if symmetry == "quarter":
        mirrors += [np.diag([-1.0, 1.0, 1.0]), np.diag([-1.0, -1.0, 1.0])]
    # the model holds 1/len(mirrors) of the body: centre of mass and inertia of the whole body,
    # scaled to the part that is modelled (the contact forces act on that part only)
    com = sum((mass[:, None] * (x @ M.T)).sum(axis=0) for M in mirrors) / (mass.sum() * len(mirrors))
    state, offsets, inv_inertia = rigid_state(x, mass, velocity, omega)
    r = x - com
    inertia = sum((mass[:, None, None] * (((r @ M.T) ** 2).sum(axis=1)[:, None, None] * np.eye(3)
                   - (r @ M.T)[:, :, None] * (r @ M.T)[:, None, :])).sum(axis=0) for M in mirrors) / len(mirrors)
    state[0:3] = com
    state[15:18] = inertia @ np.asarray(omega, float)
    dof = np.ones(6)
    if symmetry == "half":
        dof[:] = (1, 0, 1, 0, 1, 0)
    elif symmetry == "quarter":
        dof[:] = (0, 0, 1, 0, 0, 0)
    return RigidSet(state, np.linalg.inv(inertia), np.ascontiguousarray(r), nodes.astype(np.int64), dof)
