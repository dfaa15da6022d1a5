"""The Python side of the time loop: chunks of compiled cycles, the energy audit, the watchdog,
progress and cancellation hooks.

Energy audit (OpenRadioss ecrit.F, LS-DYNA GLSTAT):
    E_now = kinetic + internal (live) + hourglass + bulk-viscous + contact
    balance error = (E_now + E_eroded) / (E_0 + W_ext) - 1
W_ext is the work done on the model by prescribed velocities and the rigid wall (contact work
is internal to the model and appears as contact energy).
"""
from __future__ import annotations

import math
import time as wallclock
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

from solver.errors import Cancelled, CaseError
from solver.kernels.cycle import (C_FRICTION, C_INITIAL_STEP_LIMIT, C_MARGIN, C_MIN_SIZE, C_PROJECTILE_NORMAL,
                                  C_RADIUS, C_RIGID, C_SEARCH_SLACK, C_STEP_FRACTION, CONTACT_DT, KINETIC_NOW,
                                  MAX_PENETRATION, N_CONTACT_PARAMS, N_WORK, STATUS_CONTACT_OVERFLOW,
                                  STATUS_DT_COLLAPSE, STATUS_NONFINITE, STATUS_OK, WORK_CONTACT, WORK_EXTERNAL,
                                  WORK_WALL, energy_sums, run_cycles)
from solver.erosion import shed_eroded_mass
from solver.kernels.element_pass import CHUNK, element_pass
from solver.kernels.node_pass import N_SUMS, NODE_CHUNK
from solver.kernels.subcycle import SUB_FULL_UPDATES, SUB_UPDATES, ZONE_RADII, new_subcycle_state
from solver.contact.pairs import N_PAIR_COLUMNS, N_STATE_COLUMNS, new_contact_state
from solver.contact.step import OVERFLOW_NAMES, SEARCH_BUILDS, STAT_TOO_MANY, new_search_state
from solver.model import Model


@dataclass
class EnergyAudit:
    time: float
    kinetic: float
    internal: float
    hourglass: float
    bulk_viscous: float
    contact: float
    eroded_internal: float
    eroded_kinetic: float        # kinetic energy of nodes no live element holds (part of `kinetic`)
    external_work: float
    balance_error: float
    # kinetic energy the eroded elements of a deformable projectile took off the remnant's nodes
    # (solver/erosion.shed_eroded_mass); gone with the fragments, booked like eroded_internal
    shed_kinetic: float = 0.0

    def total(self) -> float:
        return self.kinetic + self.internal + self.hourglass + self.bulk_viscous + self.contact

    def as_dict(self) -> dict:
        return asdict(self)


CONTACT_SEARCH_INDEX = -5       # the search state's place in the contact tuple (cycle.run_cycles unpacks it)
CONTACT_STATE_INDEX = -7        # the per-node contact history's (pairs.new_contact_state)


def _contact_arguments(model: Model, contact):
    """(tuple of contact arrays, parameter row) for the compiled loop; empty stand-ins when the
    model has no contact (the loop is compiled once for both)."""
    i32 = lambda n=0: np.zeros(n, np.int32)       # noqa: E731
    i64 = lambda n=0: np.zeros(n, np.int64)       # noqa: E731
    params = np.zeros(N_CONTACT_PARAMS)
    if contact is None:
        empty_grid = (np.zeros(3), 1.0, np.ones(3, np.int64), np.zeros(2, np.int64), i64())
        arrays = (np.zeros((0, 12), np.int32), i32(), i32(), *empty_grid, *empty_grid, i64(), i64(),
                  i64(), np.zeros(model.n_nodes, np.uint8), np.zeros((0, 3)), i64(), np.zeros(0), i64(),
                  np.zeros(3), np.zeros(3, np.int64), i64(1), i64(), i64(1),
                  np.zeros((0, N_PAIR_COLUMNS)), np.zeros((1, N_STATE_COLUMNS)), i64(), new_search_state(),
                  np.zeros((0, 3)), np.zeros((0, 3)), i64(), i64())
        return arrays, params, 0
    faces = contact.faces
    capacity = min(faces.n_faces, model.n_nodes, 500_000) + 4096
    grid_cells = 2_000_000
    arrays = (faces.kernel_nodes(), faces.owner, faces.other, *contact.target_face_grid.arrays(),
              *contact.target_node_grid.arrays(), contact.projectile_faces, contact.projectile_nodes,
              np.zeros(model.n_nodes, np.int64), np.zeros(model.n_nodes, np.uint8), np.zeros((model.n_nodes, 3)),
              np.zeros(capacity, np.int64), np.zeros(capacity), np.zeros(capacity, np.int64),
              np.zeros(3), np.zeros(3, np.int64), np.zeros(grid_cells + 1, np.int64),
              np.zeros(8 * capacity, np.int64), np.zeros(grid_cells + 1, np.int64),
              np.zeros((capacity, N_PAIR_COLUMNS)),
              new_contact_state(model.n_nodes, contact.release_speed, contact.memory_steps),
              # candidate target faces near the projectile (a Verlet list, solver/contact/step.py)
              np.zeros(faces.n_faces, np.int64), new_search_state(),
              # predicted positions and sweep displacements of the kinematic contact (rigid projectile)
              np.zeros((model.n_nodes, 3)), np.zeros((model.n_nodes, 3)),
              # the target nodes listed with the candidate faces; the contact pass that last checked each
              # intact gel cell (solver/contact/step.py SEARCH_NODE_COUNT, SEARCH_PASSES)
              np.zeros(len(contact.target_node_grid.ids), np.int64), np.full(model.n_elements, -1, np.int64))
    params[C_MARGIN] = contact.margin
    params[C_SEARCH_SLACK] = contact.search_slack_radii * contact.projectile_radius
    params[C_FRICTION] = contact.friction
    params[C_STEP_FRACTION] = contact.step_fraction
    params[C_MIN_SIZE] = contact.min_target_size
    params[C_RADIUS] = contact.projectile_radius
    params[C_RIGID] = 1.0 if bool((faces.owner[contact.projectile_faces] == -2).all()) else 0.0
    params[C_PROJECTILE_NORMAL] = 1.0 if contact.projectile_normal else 0.0
    vmax = float(np.abs(model.v[contact.projectile_nodes]).max()) if len(contact.projectile_nodes) else 0.0
    params[C_INITIAL_STEP_LIMIT] = contact.step_fraction * contact.min_target_size / vmax if vmax > 0 else 1e300
    return arrays, params, 0


def _rigid_arguments(rigid):
    if rigid is None:
        return (np.zeros(25), np.eye(3), np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(6))
    return (rigid.state, rigid.inv_inertia, rigid.offsets, rigid.nodes, rigid.dof_mask)


class WatchdogError(CaseError):
    """The run was stopped because it went numerically wrong; the message says what and where."""


class Simulation:
    """Drives a Model through time.

    dt_floor_fraction: the run stops (WatchdogError naming the element) if the stable time step
    falls below this fraction of its initial value. max_energy_error: stop when the energy
    balance error exceeds it (None: never). subcycling: elements and nodes away from the projectile
    take 2 or 4 fine steps at once (solver/kernels/subcycle.py, planner effect time_subcycling)."""

    def __init__(self, model: Model, *, dt_floor_fraction: float = 0.01, dt_cap: float = 1e-3,
                 max_energy_error: float | None = 0.25, contact=None, rigid=None,
                 shedding_elements: np.ndarray | None = None, subcycling: bool = False):
        self.model = model
        m = model
        self.contact = contact
        self.rigid = rigid
        self._contact_args = _contact_arguments(model, contact)
        self._rigid_args = _rigid_arguments(rigid)
        zone = ZONE_RADII * contact.projectile_radius if contact is not None else 0.0
        self.subcycling = bool(subcycling)
        self._subcycle = new_subcycle_state(m.n_elements, m.n_nodes, self.subcycling, zone)
        self._subcycle_off = new_subcycle_state(m.n_elements, m.n_nodes, False)
        self.time = 0.0
        self.dt = 0.0
        self.steps = 0
        self.dt_initial: float | None = None
        self.dt_floor_fraction = dt_floor_fraction
        self.dt_cap = dt_cap
        self.max_energy_error = max_energy_error
        self.dt_element = -1
        self.eroded_count = 0
        self.work_totals = np.zeros(N_WORK)
        self.work_totals[CONTACT_DT] = self._contact_args[1][C_INITIAL_STEP_LIMIT] if contact is not None else 1e300
        self._contact_count = np.zeros(1, np.int64)
        self._contact_stats = np.zeros(4)
        self.chunk_dt = np.zeros(math.ceil(m.n_elements / CHUNK))
        self.chunk_dt_element = np.zeros(self.chunk_dt.shape[0], dtype=np.int64)
        self.chunk_died = np.zeros(self.chunk_dt.shape[0], dtype=np.int64)
        self.chunk_sums = np.zeros((math.ceil(m.n_nodes / NODE_CHUNK), N_SUMS))
        self.initial_energy: float | None = None
        self.wall_seconds = 0.0
        # elements whose mass leaves with them when they erode (a deformable projectile's fragments,
        # solver/erosion.shed_eroded_mass), what they took off so far
        self.shedding_elements = (np.zeros(0, np.int64) if shedding_elements is None
                                  else np.ascontiguousarray(shedding_elements, dtype=np.int64))
        self._shed = np.zeros(len(self.shedding_elements), dtype=np.bool_)
        self.shed_kinetic = 0.0
        self.shed_mass = 0.0

    @classmethod
    def for_case(cls, case) -> "Simulation":
        """The simulation of a built case (solver/builder.build_case) as run_case runs it: its contact, its rigid
        projectile if any, the planner's time subcycling, and a deformable projectile's eroded elements as
        fragments whose mass leaves the remnant (solver/erosion.shed_eroded_mass; a rigid one never erodes,
        its elements carry no stress)."""
        return cls(case.model, contact=case.contact, rigid=case.rigid,
                   shedding_elements=case.projectile_element_ids if case.rigid is None else None,
                   subcycling=case.effects.time_subcycling)

    # ------------------------------------------------------------------------------------
    def _cycles(self, max_steps: int, t_end: float) -> None:
        m = self.model
        if len(self.shedding_elements):
            # before the cycles, so that their kinetic energy sum already has the lighter nodes when
            # the audit books what was taken off (the elements that die in these cycles are taken
            # at the next call: at most one history interval later in run_case)
            kinetic, taken = shed_eroded_mass(self.shedding_elements, self._shed, m.alive, m.conn, m.material,
                                              m.mat_params, m.vol0, m.mass, m.v, m.node_slot_ptr, m.node_slots)
            self.shed_kinetic += kinetic
            self.shed_mass += taken
            if taken > 0.0:
                m.refresh_contact_mass()
        dt_floor = 0.0 if self.dt_initial is None else self.dt_floor_fraction * self.dt_initial
        wall_on = m.wall_z is not None
        started = wallclock.perf_counter()
        time, dt, steps, status, element, died = run_cycles(
            max_steps, t_end, self.time, self.dt, m.time_step_safety, dt_floor, self.dt_cap,
            m.x, m.v, m.mass, m.constrained, m.external_force, m.node_slot_ptr, m.node_slots,
            m.conn, m.material, m.mat_params, m.vol0, m.length0, m.vol, m.dev_stress, m.pressure, m.plastic_strain,
            m.energy, m.temperature, m.alive, m.bulk_visc_energy, m.hourglass_energy, m.element_forces,
            m.hourglass_previous, m.bulk_visc_previous, m.hourglass_coef, m.q_quadratic, m.q_linear, wall_on, 0.0 if m.wall_z is None else m.wall_z,
            self.chunk_dt, self.chunk_dt_element, self.chunk_died, self.chunk_sums, self.work_totals,
            self.contact is not None, *self._contact_args[:2], self._contact_count, self._contact_stats,
            self.rigid is not None, self._rigid_args,
            m.integration_point_arrays(), m.tie_arrays(), self._subcycle)
        self.wall_seconds += wallclock.perf_counter() - started
        self.time, self.dt, self.steps = time, dt, self.steps + steps
        self.dt_element = element
        self.eroded_count += died
        if self.dt_initial is None and self.steps > 0:
            self.dt_initial = dt
        if status == STATUS_DT_COLLAPSE:
            raise WatchdogError(
                f"time step collapsed below {self.dt_floor_fraction:.0%} of its initial value "
                f"({self.dt_initial:.3e} s) at t = {time * 1e3:.4f} ms, step {self.steps}: element "
                f"{self._element_label(element)} is being crushed or distorted")
        if status == STATUS_NONFINITE:
            raise WatchdogError(f"non-finite velocity or time step at t = {time * 1e3:.4f} ms, step {self.steps}: "
                                f"{self._nonfinite_origin()} (last time-step element "
                                f"{self._element_label(element)})")
        if status == STATUS_CONTACT_OVERFLOW:
            what = OVERFLOW_NAMES.get(int(self._contact_stats[STAT_TOO_MANY]), "?")
            raise WatchdogError(f"contact search buffers overflowed at t = {time * 1e3:.4f} ms, step {self.steps}: "
                                f"too many {what}")
        assert status == STATUS_OK

    def element_pass_only(self, dt_old: float) -> None:
        """One element pass on the model's current state and nothing else (no node update, contact
        or time-step choice): for checks that drive the kernels step by step with prescribed
        motions (solver/verify/cases.py, the element unit tests). dt_old: the step that ended at
        the current configuration (0 for the initial stress)."""
        m = self.model
        element_pass(m.x, m.v, m.conn, m.material, m.mat_params, m.vol0, m.length0, m.vol, m.dev_stress, m.pressure,
                     m.plastic_strain, m.energy, m.temperature, m.alive, m.bulk_visc_energy, m.hourglass_energy,
                     m.element_forces, m.hourglass_previous, m.bulk_visc_previous, dt_old, m.hourglass_coef,
                     m.q_quadratic, m.q_linear, self.chunk_dt, self.chunk_dt_element, self.chunk_died,
                     m.integration_point_arrays(), self._subcycle_off, 0, self.time)

    def _nonfinite_origin(self) -> str:
        """Where the non-finite values are: each step a NaN spreads from its node one element
        layer outwards, so the origin is the bad node nearest the centre of the bad region
        (in initial coordinates, as the current ones are NaN there)."""
        m = self.model
        bad_node = ~(np.isfinite(m.x).all(axis=1) & np.isfinite(m.v).all(axis=1))
        bad_element = ~np.isfinite(m.dev_stress).all(axis=1) | ~np.isfinite(m.pressure) | bad_node[m.conn].any(axis=1)
        if not bad_node.any() and not bad_element.any():
            return "no non-finite node or element found (the time step itself)"
        elements = np.flatnonzero(bad_element)
        node = -1
        if bad_node.any():
            nodes = np.flatnonzero(bad_node)
            centre = m.x0[nodes].mean(axis=0)
            node = int(nodes[np.argmin(((m.x0[nodes] - centre) ** 2).sum(axis=1))])
        holding = [int(e) for e in elements if node >= 0 and node in m.conn[e]] or [int(elements[0])]
        return (f"{int(bad_node.sum())} nodes and {len(elements)} elements non-finite, centred on node {node} "
                f"of element {self._element_label(holding[0])}")

    def _element_label(self, element: int) -> str:
        m = self.model
        if element < 0:
            return "(none)"
        original = int(m.original_element[element]) if m.original_element is not None else element
        return f"{original} ({m.materials[m.material[element]].name})"

    # ------------------------------------------------------------------------------------
    def start(self) -> EnergyAudit:
        """First cycle (dt_old = 0: forces from the initial state) and the initial energy."""
        if self.steps == 0:
            self._cycles(1, math.inf)
            a = self.audit(record_initial=True)
            return a
        return self.audit()

    def advance(self, t_end: float, *, max_steps: int = 10 ** 9, chunk_steps: int = 200,
                on_chunk: Callable[["Simulation"], None] | None = None,
                should_cancel: Callable[[], bool] | None = None) -> None:
        """Run until t_end; between chunks call on_chunk(self) and check should_cancel."""
        if self.steps == 0:
            self.start()
        target_steps = self.steps + max_steps
        while self.time < t_end * (1 - 1e-12) and self.steps < target_steps:
            if should_cancel is not None and should_cancel():
                raise Cancelled(f"cancelled at t = {self.time * 1e3:.4f} ms")
            self._cycles(min(chunk_steps, target_steps - self.steps), t_end)
            if on_chunk is not None:
                on_chunk(self)
            self._check_energy()

    def _check_energy(self) -> None:
        if self.max_energy_error is None or self.initial_energy is None:
            return
        a = self.audit()
        scale = max(abs(self.initial_energy + a.external_work), 1e-300)
        if abs(a.balance_error) > self.max_energy_error and scale > 0:
            raise WatchdogError(f"energy balance error {a.balance_error:+.1%} at t = {self.time * 1e3:.4f} ms "
                                f"(step {self.steps}): the run is unstable (energy is "
                                f"{'growing' if a.balance_error > 0 else 'lost'}); last time-step element "
                                f"{self._element_label(self.dt_element)}")

    def audit(self, record_initial: bool = False) -> EnergyAudit:
        m = self.model
        internal, eroded, viscous, hourglass, free_kinetic = energy_sums(
            m.vol0, m.energy, m.alive, m.bulk_visc_energy, m.hourglass_energy, m.conn, m.mass, m.v)
        kinetic = float(self.work_totals[KINETIC_NOW])
        external = float(self.work_totals[WORK_EXTERNAL] + self.work_totals[WORK_WALL])
        contact = -float(self.work_totals[WORK_CONTACT])
        now = kinetic + internal + hourglass + viscous + contact
        if record_initial or self.initial_energy is None:
            self.initial_energy = now - external
        reference = self.initial_energy + external
        error = (now + eroded + self.shed_kinetic) / reference - 1.0 if reference != 0.0 else 0.0
        return EnergyAudit(self.time, kinetic, internal, hourglass, viscous, contact, eroded,
                           free_kinetic, external, error, self.shed_kinetic)

    @property
    def contact_search_builds(self) -> int:
        """How often the contact's candidate list of target faces was rebuilt (0 without contact)."""
        if self.contact is None:
            return 0
        return int(self._contact_args[0][CONTACT_SEARCH_INDEX][SEARCH_BUILDS])

    @property
    def element_update_ratio(self) -> float:
        """Element updates done over those a run without subcycling would have done in the same steps
        (1.0 without subcycling)."""
        full = float(self._subcycle[0][SUB_FULL_UPDATES])
        return float(self._subcycle[0][SUB_UPDATES]) / full if self.subcycling and full > 0 else 1.0

    @property
    def max_penetration_ratio(self) -> float:
        """Worst depth of a projectile node inside live gelatin, over the face size, so far."""
        return float(self.work_totals[MAX_PENETRATION])
