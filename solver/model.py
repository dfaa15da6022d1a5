"""Model: the flat structure-of-arrays state the kernels work on, built from a mesh and materials.

Everything here is SI. Elements are stored grouped by material (contiguous ranges) so each
material's elements run together through the element pass. Building a model validates the
mesh and the material cards first and raises `ModelError`/`MaterialError` naming the element
or field at fault, before any time stepping.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solver.materials.params import NPARAM, pack_material
from solver.reference.materials import Material

X_DOF, Y_DOF, Z_DOF = 1, 2, 4
ALL_DOFS = X_DOF | Y_DOF | Z_DOF
RIGID_NODE = 8          # the node belongs to a rigid body: the rigid-body update moves it
TIED_NODE = 16          # a hanging node tied to an edge (solver/kernels/ties.py moves it)


class ModelError(ValueError):
    """A model that cannot be simulated; the message names the element, node or field."""


def element_geometry(nodes: np.ndarray, elements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact volumes of trilinear hexes (the same FB volume the kernel uses) and their time-step
    lengths (volume over the largest face, as the kernel computes them)."""
    from solver.kernels.geometry import hex_volumes_and_lengths
    return hex_volumes_and_lengths(np.ascontiguousarray(nodes, dtype=np.float64),
                                   np.ascontiguousarray(elements, dtype=np.int32))


def node_slot_table(elements: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR table node -> flat slots e*8 + a of its element corners, in increasing slot order.

    The node pass sums element forces in exactly this order, which makes assembly independent
    of the thread count."""
    flat_nodes = elements.reshape(-1).astype(np.int64)
    order = np.argsort(flat_nodes, kind="stable")           # stable: slots ascending per node
    counts = np.bincount(flat_nodes, minlength=n_nodes)
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(counts, out=ptr[1:])
    return ptr, order.astype(np.int64)


@dataclass
class Model:
    # nodes
    x: np.ndarray                  # (nn,3) current coordinates [m]
    x0: np.ndarray                 # (nn,3) initial coordinates [m]
    v: np.ndarray                  # (nn,3) velocities [m/s] (half-step values while running)
    mass: np.ndarray               # (nn,) lumped mass [kg]
    constrained: np.ndarray        # (nn,) uint8, bit 0/1/2 = x/y/z velocity prescribed
    external_force: np.ndarray     # (nn,3) [N] (contact forces are added here)
    node_slot_ptr: np.ndarray
    node_slots: np.ndarray
    # elements
    conn: np.ndarray               # (ne,8) int32
    material: np.ndarray           # (ne,) int32 index into materials
    materials: list[Material]
    mat_params: np.ndarray         # (nmat, NPARAM)
    vol0: np.ndarray
    length0: np.ndarray            # (ne,) initial time-step length (volume / largest face) [m]
    vol: np.ndarray
    dev_stress: np.ndarray         # (ne,6) xx yy zz xy yz zx [Pa]
    pressure: np.ndarray           # (ne,) EOS pressure [Pa], + in compression
    plastic_strain: np.ndarray
    energy: np.ndarray             # internal energy per initial volume [J/m^3]
    temperature: np.ndarray        # [K]
    alive: np.ndarray              # stress factor: 1 alive, 0 eroded
    bulk_visc_energy: np.ndarray   # [J]
    hourglass_energy: np.ndarray   # [J]
    element_forces: np.ndarray     # (ne,8,3) [N]
    hourglass_previous: np.ndarray  # (ne,24) last cycle's hourglass mode forces (energy trapezoid), then the stiffness form's springs
    bulk_visc_previous: np.ndarray  # (ne,) last cycle's bulk viscosity q [Pa] (energy trapezoid)
    # Gauss-point state of the selective-reduced elements (solver/kernels/hex8_selective.py):
    # element e's points are row integration_point_slot[e] (-1: a one-point element); the
    # element's dev_stress / plastic_strain / temperature hold the averages over its points
    integration_point_slot: np.ndarray   # (ne,) int32
    ip_dev_stress: np.ndarray            # (n_sr, 8, 6) [Pa]
    ip_plastic_strain: np.ndarray        # (n_sr, 8)
    ip_temperature: np.ndarray           # (n_sr, 8) [K]
    ip_damage: np.ndarray                # (n_sr, 8) Cockcroft-Latham damage W / W_c (solver/erosion.py)
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    element_sets: dict[str, np.ndarray] = field(default_factory=dict)
    # tied hanging nodes (tie_hanging_nodes): slave i moves as (1 - w_i) x[masters[i, 0]] + w_i x[masters[i, 1]]
    tie_slaves: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    tie_masters: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    tie_weights: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tie_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (nn, 3) scratch when tied
    # the mass the contact sees (nn,): `mass`, except that a tied node keeps the share it passed on
    # (tie_slave_mass); refresh_contact_mass() after anything changes `mass` during a run
    contact_mass: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tie_slave_mass: np.ndarray = field(default_factory=lambda: np.zeros(0))
    original_element: np.ndarray | None = None   # mesh index of each stored element
    # numerical controls
    hourglass_coef: float = 0.1    # FB viscous hourglass coefficient (LS-DYNA QM / Radioss h default)
    q_quadratic: float = 1.5       # LS-DYNA *CONTROL_BULK_VISCOSITY Q1
    q_linear: float = 0.06         # LS-DYNA Q2
    time_step_safety: float = 0.9  # LS-DYNA TSSFAC / Radioss DTFAC in 3-D
    wall_z: float | None = None    # frictionless rigid wall z = wall_z (nodes stay above it)

    @property
    def n_nodes(self) -> int:
        return self.x.shape[0]

    @property
    def n_elements(self) -> int:
        return self.conn.shape[0]

    def bytes_per_element(self) -> float:
        arrays = [getattr(self, f) for f in (
            "x", "x0", "v", "mass", "constrained", "external_force", "node_slot_ptr", "node_slots", "conn",
            "material", "vol0", "length0", "vol", "dev_stress", "pressure", "plastic_strain", "energy", "temperature",
            "alive", "bulk_visc_energy", "hourglass_energy", "element_forces", "hourglass_previous",
            "bulk_visc_previous", "integration_point_slot", "ip_dev_stress", "ip_plastic_strain",
            "ip_temperature", "ip_damage")]
        return sum(a.nbytes for a in arrays) / self.n_elements

    def integration_point_arrays(self) -> tuple:
        """The selective-reduced elements' state as the element pass takes it."""
        return (self.integration_point_slot, self.ip_dev_stress, self.ip_plastic_strain, self.ip_temperature,
                self.ip_damage)

    def tie_arrays(self) -> tuple:
        """The tied hanging nodes as the time loop takes them (solver/kernels/ties.py)."""
        return self.tie_slaves, self.tie_masters, self.tie_weights, self.tie_force, self.contact_mass

    def tie_hanging_nodes(self, slaves, masters, weights) -> None:
        """Tie each slave to the edge masters[i, 0] -> masters[i, 1] at the fraction weights[i].

        The slave's lumped mass moves to its masters ((1 - w) and w of it; the slave keeps 0, so
        sums of nodal mass and kinetic energy count it once), and it is marked TIED_NODE. The
        contact sees the slave with its own share (contact_mass): a bullet that reaches the
        coarsened far field pushes it with a finite compliance, 1 / m_s instead of the tied
        node's true (1 - w)^2 / m_0 + w^2 / m_1 (about 4x smaller), so the kinematic contact
        removes a penetration there over a few steps instead of one; the force reaches the
        masters through tie_gather. The
        slaves must sit on their edges (checked: the tie would otherwise move them at the start)
        and no master may itself be a slave."""
        slaves = np.asarray(slaves, dtype=np.int64)
        masters = np.asarray(masters, dtype=np.int64).reshape(-1, 2)
        weights = np.asarray(weights, dtype=np.float64)
        if len(slaves) == 0:
            return
        if len(self.tie_slaves):
            raise ModelError("the model already has tied nodes")
        if np.isin(masters, slaves).any():
            raise ModelError("a tied node's master is itself tied")
        on_edge = (1 - weights)[:, None] * self.x0[masters[:, 0]] + weights[:, None] * self.x0[masters[:, 1]]
        miss = np.linalg.norm(on_edge - self.x0[slaves], axis=1)
        edge = np.linalg.norm(self.x0[masters[:, 1]] - self.x0[masters[:, 0]], axis=1)
        if (miss > 1e-9 * edge).any():
            bad = int(np.argmax(miss / edge))
            raise ModelError(f"tied node {slaves[bad]} is {miss[bad]:.3e} m off its edge")
        self.tie_slave_mass = self.mass[slaves].copy()
        np.add.at(self.mass, masters[:, 0], (1 - weights) * self.tie_slave_mass)
        np.add.at(self.mass, masters[:, 1], weights * self.tie_slave_mass)
        self.mass[slaves] = 0.0
        self.constrained[slaves] |= np.uint8(TIED_NODE)
        self.tie_slaves, self.tie_masters, self.tie_weights = slaves, masters, weights
        self.tie_force = np.zeros((self.n_nodes, 3))
        self.contact_mass = np.empty_like(self.mass)
        self.refresh_contact_mass()

    def refresh_contact_mass(self) -> None:
        """contact_mass = mass, with the tied nodes' own shares (a no-op without ties). Call it when
        `mass` changes during a run (Simulation does, after shedding a projectile's eroded mass):
        the contact would otherwise push the shed nodes with their old mass."""
        if len(self.tie_slaves):
            self.contact_mass[:] = self.mass
            self.contact_mass[self.tie_slaves] = self.tie_slave_mass

    # ---- boundary conditions -------------------------------------------------------------
    def constrain(self, nodes: np.ndarray, dofs: int, velocity: tuple[float, float, float] | None = None):
        """Prescribe the velocity of the given DOFs of nodes (0 unless `velocity` is given)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        self.constrained[nodes] |= np.uint8(dofs)
        for i, bit in enumerate((X_DOF, Y_DOF, Z_DOF)):
            if dofs & bit:
                self.v[nodes, i] = 0.0 if velocity is None else velocity[i]

    def symmetry_plane(self, nodes: np.ndarray, normal_axis: int):
        """Zero normal velocity on a symmetry plane (normal along x, y or z = 0, 1, 2)."""
        self.constrain(nodes, (X_DOF, Y_DOF, Z_DOF)[normal_axis])

    def fix(self, nodes: np.ndarray):
        self.constrain(nodes, ALL_DOFS)

    def set_velocity(self, nodes: np.ndarray, velocity) -> None:
        """Initial velocity of free DOFs (constrained DOFs keep their prescribed value)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        vel = np.broadcast_to(np.asarray(velocity, dtype=np.float64), (len(nodes), 3))
        for i, bit in enumerate((X_DOF, Y_DOF, Z_DOF)):
            free = (self.constrained[nodes] & bit) == 0
            self.v[nodes[free], i] = vel[free, i]

    # ---- derived fields for output ----------------------------------------------------------
    def von_mises(self) -> np.ndarray:
        s = self.dev_stress
        j2 = (s[:, 0] ** 2 + s[:, 1] ** 2 + s[:, 2] ** 2) + 2.0 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2)
        return np.sqrt(1.5 * j2) * (self.alive > 0)

    def material_names(self) -> list[str]:
        return [m.name for m in self.materials]


def build_model(nodes: np.ndarray, elements: np.ndarray, element_material: np.ndarray,
                materials: list[Material], *, strain_rate: bool = True, thermal_softening: bool = True,
                node_sets: dict | None = None, element_sets: dict | None = None,
                require_positive_corners: bool = True) -> Model:
    """Validate and assemble a Model. element_material[e] indexes `materials`.

    Raises ModelError naming the first bad element (inverted, degenerate, bad node index) and
    MaterialError naming the material field, before any time stepping."""
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    elements = np.ascontiguousarray(elements, dtype=np.int32)
    element_material = np.ascontiguousarray(element_material, dtype=np.int32)
    n_nodes, n_elements = nodes.shape[0], elements.shape[0]
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise ModelError(f"nodes must have shape (n, 3), got {nodes.shape}")
    if elements.ndim != 2 or elements.shape[1] != 8 or n_elements == 0:
        raise ModelError(f"elements must have shape (n, 8) with n > 0, got {elements.shape}")
    bad_nodes = np.flatnonzero(~np.isfinite(nodes).all(axis=1))
    if bad_nodes.size:
        raise ModelError(f"node {bad_nodes[0]} has a non-finite coordinate {nodes[bad_nodes[0]].tolist()}")
    out_of_range = np.flatnonzero((elements < 0).any(axis=1) | (elements >= n_nodes).any(axis=1))
    if out_of_range.size:
        raise ModelError(f"element {out_of_range[0]} refers to a node outside 0..{n_nodes - 1}")
    if element_material.shape != (n_elements,) or element_material.min() < 0 \
            or element_material.max() >= len(materials):
        raise ModelError("element_material must give every element a material index into `materials`")
    from solver.kernels.geometry import first_bad_element
    bad, reason = first_bad_element(nodes, elements, require_positive_corners)
    if bad >= 0:
        raise ModelError(f"element {bad} is {reason} (nodes {elements[bad].tolist()}); "
                         "check its node order (VTK hexahedron) and coordinates")
    # group elements by material (stable: mesh order kept inside each material)
    order = np.argsort(element_material, kind="stable")
    if (order != np.arange(n_elements)).any():
        elements = np.ascontiguousarray(elements[order])
        element_material = np.ascontiguousarray(element_material[order])
        new_index = np.empty(n_elements, dtype=np.int64)
        new_index[order] = np.arange(n_elements)
        element_sets = {k: np.sort(new_index[np.asarray(v, dtype=np.int64)]) for k, v in (element_sets or {}).items()}
    mat_params = np.zeros((len(materials), NPARAM))
    for i, mat in enumerate(materials):
        mat_params[i] = pack_material(mat, strain_rate=strain_rate, thermal_softening=thermal_softening)
    vol0, length0 = element_geometry(nodes, elements)
    density = mat_params[element_material, 0]
    mass = np.zeros(n_nodes)
    np.add.at(mass, elements.reshape(-1), np.repeat(density * vol0 / 8.0, 8))
    if (mass <= 0).any():
        orphan = int(np.flatnonzero(mass <= 0)[0])
        raise ModelError(f"node {orphan} belongs to no element (no mass); remove unused nodes")
    ptr, slots = node_slot_table(elements, n_nodes)
    from solver.materials.params import ELEMENT_FORMULATION, SELECTIVE_REDUCED, T_INITIAL
    selective = mat_params[element_material, ELEMENT_FORMULATION] == SELECTIVE_REDUCED
    slot = np.full(n_elements, -1, dtype=np.int32)
    slot[selective] = np.arange(int(selective.sum()), dtype=np.int32)
    temperature = mat_params[element_material, T_INITIAL].copy()
    return Model(
        x=nodes.copy(), x0=nodes.copy(), v=np.zeros_like(nodes), mass=mass,
        constrained=np.zeros(n_nodes, dtype=np.uint8), external_force=np.zeros_like(nodes),
        node_slot_ptr=ptr, node_slots=slots,
        conn=elements, material=element_material, materials=list(materials), mat_params=mat_params,
        vol0=vol0, length0=length0, vol=vol0.copy(), dev_stress=np.zeros((n_elements, 6)), pressure=np.zeros(n_elements),
        plastic_strain=np.zeros(n_elements), energy=np.zeros(n_elements),
        temperature=temperature, alive=np.ones(n_elements),
        bulk_visc_energy=np.zeros(n_elements), hourglass_energy=np.zeros(n_elements),
        element_forces=np.zeros((n_elements, 8, 3)),
        hourglass_previous=np.zeros((n_elements, 24)), bulk_visc_previous=np.zeros(n_elements),
        integration_point_slot=slot, ip_dev_stress=np.zeros((int(selective.sum()), 8, 6)),
        ip_plastic_strain=np.zeros((int(selective.sum()), 8)),
        ip_temperature=np.repeat(temperature[selective][:, None], 8, axis=1),
        ip_damage=np.zeros((int(selective.sum()), 8)),
        node_sets=dict(node_sets or {}), element_sets=dict(element_sets or {}),
        original_element=order.astype(np.int64),
    )
