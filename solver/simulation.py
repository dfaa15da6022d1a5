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
from solver.kernels.cycle import STATUS_DT_COLLAPSE, STATUS_NONFINITE, STATUS_OK, energy_sums, run_cycles
from solver.kernels.element_pass import CHUNK
from solver.kernels.node_pass import N_SUMS, NODE_CHUNK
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

    def total(self) -> float:
        return self.kinetic + self.internal + self.hourglass + self.bulk_viscous + self.contact

    def as_dict(self) -> dict:
        return asdict(self)


class WatchdogError(CaseError):
    """The run was stopped because it went numerically wrong; the message says what and where."""


class Simulation:
    """Drives a Model through time.

    dt_floor_fraction: the run stops (WatchdogError naming the element) if the stable time step
    falls below this fraction of its initial value. max_energy_error: stop when the energy
    balance error exceeds it (None: never)."""

    def __init__(self, model: Model, *, dt_floor_fraction: float = 0.01, dt_cap: float = 1e-3,
                 max_energy_error: float | None = 0.25):
        self.model = model
        m = model
        self.time = 0.0
        self.dt = 0.0
        self.steps = 0
        self.dt_initial: float | None = None
        self.dt_floor_fraction = dt_floor_fraction
        self.dt_cap = dt_cap
        self.max_energy_error = max_energy_error
        self.dt_element = -1
        self.eroded_count = 0
        self.contact_energy = 0.0
        self.work_totals = np.zeros(3)
        self.chunk_dt = np.zeros(math.ceil(m.n_elements / CHUNK))
        self.chunk_dt_element = np.zeros(self.chunk_dt.shape[0], dtype=np.int64)
        self.chunk_died = np.zeros(self.chunk_dt.shape[0], dtype=np.int64)
        self.chunk_sums = np.zeros((math.ceil(m.n_nodes / NODE_CHUNK), N_SUMS))
        self.initial_energy: float | None = None
        self.wall_seconds = 0.0

    # ------------------------------------------------------------------------------------
    def _cycles(self, max_steps: int, t_end: float) -> None:
        m = self.model
        dt_floor = 0.0 if self.dt_initial is None else self.dt_floor_fraction * self.dt_initial
        wall_on = m.wall_z is not None
        started = wallclock.perf_counter()
        time, dt, steps, status, element, died = run_cycles(
            max_steps, t_end, self.time, self.dt, m.time_step_safety, dt_floor, self.dt_cap,
            m.x, m.v, m.mass, m.constrained, m.external_force, m.node_slot_ptr, m.node_slots,
            m.conn, m.material, m.mat_params, m.vol0, m.vol, m.dev_stress, m.pressure, m.plastic_strain,
            m.energy, m.temperature, m.alive, m.bulk_visc_energy, m.hourglass_energy, m.element_forces,
            m.hourglass_coef, m.q_quadratic, m.q_linear, wall_on, 0.0 if m.wall_z is None else m.wall_z,
            self.chunk_dt, self.chunk_dt_element, self.chunk_died, self.chunk_sums, self.work_totals)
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
            raise WatchdogError(f"non-finite velocity or time step at t = {time * 1e3:.4f} ms, step {self.steps} "
                                f"(last time-step element {self._element_label(element)})")
        assert status == STATUS_OK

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
        kinetic = float(self.work_totals[2])
        external = float(self.work_totals[0] + self.work_totals[1])
        now = kinetic + internal + hourglass + viscous + self.contact_energy
        if record_initial or self.initial_energy is None:
            self.initial_energy = now - external
        reference = self.initial_energy + external
        error = (now + eroded) / reference - 1.0 if reference != 0.0 else 0.0
        return EnergyAudit(self.time, kinetic, internal, hourglass, viscous, self.contact_energy, eroded,
                           free_kinetic, external, error)
