"""What a running case records: projectile histories (at the preset's interval, <= 1 us),
stressed-zone samples, field snapshots (result file + browser files), and at the end the
analysis, plots and the summary. Quantities of half and quarter models are reported for the
whole body (masses and energies scaled by the symmetry factor).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from solver.analysis.channel import permanent_channel
from solver.analysis.energy_deposit import energy_deposit_profile
from solver.analysis.fragments import remnant_and_fragments
from solver.analysis.penetration import deepest_inside
from solver.analysis.stressed_zone import stressed_zone
from solver.analysis.trajectory import DEFAULT_STOP_SPEED, analyse_trajectory
from solver.builder import CaseModel
from solver.output.vtkhdf import ResultWriter
from solver.output.vtp import BrowserExporter
from solver.presets import TUMBLE_YAW_DEG, accuracy_cautions

SYMMETRY_FACTOR = {"full": 1.0, "half": 2.0, "quarter": 4.0}
ZONE_SAMPLES = 60          # stressed-zone samples over the run (besides snapshots)
STOP_SPEED = 2.0           # m/s: below it the projectile counts as stopped
STOP_TIME = 50e-6          # [s] how long it must stay below STOP_SPEED to count as stopped
# A projectile that has left the block has its exit velocity (solver/analysis/trajectory.py takes it where
# the rear crosses the back face, or at the first sample wholly outside a side face): the run ends when it has
# cleared the back face by one length of its own or flown this long since it left, whichever comes first
# (`finished`). One length alone cost the
# slow tumblers most: the 7N6 preview leaving at 80 m/s flew 0.33 ms of its 1.58 ms clear of the block
# (21 % of the run), one leaving at 35 m/s 0.90 of 2.49 ms. The same span as a stop must last. (The end
# time estimate, solver/estimate.py end_time, keeps the whole length: it also sets the cap.)
EXIT_FLIGHT_TIME = STOP_TIME   # [s]
MATERIAL_ID_GEL = 0



def live_projectile_nodes(case) -> np.ndarray:
    """The projectile's surface nodes the penetration check probes: all of a rigid body's; of a
    deforming projectile those a live element still holds -- a node whose elements all eroded is
    debris of the bullet, which the contact lets go (solver/contact/step.py node_is_live), not part
    of the projectile any more."""
    nodes = case.contact.projectile_nodes
    if case.rigid is not None:
        return nodes
    m = case.model
    elements = case.projectile_element_ids
    live = elements[m.alive[elements] > 0.0]
    return nodes[np.isin(nodes, m.conn[live])]


def _onto_symmetry_planes(vector: np.ndarray, symmetry: str) -> np.ndarray:
    """The vector with the components across the model's symmetry planes zeroed (y for a half model,
    x and y for a quarter one): a reduced model's bullet centre, velocity and axis lie in its planes."""
    if symmetry in ("half", "quarter"):
        vector[1] = 0.0
    if symmetry == "quarter":
        vector[0] = 0.0
    return vector


def _widest_radius(x: np.ndarray, centre: np.ndarray, direction: np.ndarray) -> float:
    """Largest distance of the points x from the line through centre along the unit direction."""
    r = x - centre
    radial = r - np.outer(r @ direction, direction)
    return float(np.sqrt((radial ** 2).sum(axis=1)).max())


class CaseRecorder:
    def __init__(self, case: CaseModel, out_dir: Path, t_end: float):
        self.case = case
        m = case.model
        scene = case.scene
        self.out_dir = out_dir
        self.t_end = t_end
        self.factor = SYMMETRY_FACTOR[case.symmetry]
        self.interval = case.preset.history_interval
        self.next_sample = 0.0
        if scene.snapshot_times_ms:
            self.snapshot_times = [t * 1e-3 for t in scene.snapshot_times_ms]
        else:
            self.snapshot_times = list(np.linspace(0.0, t_end, case.preset.snapshots)[1:])
        self.zone_interval = t_end / ZONE_SAMPLES
        self.next_zone = 0.0
        self.last_snapshot_time = -1.0
        p = case.projectile_node_ids
        self.p_nodes = p
        # nose and tail groups (by position along the initial axis) define the bullet axis
        axis0 = case.impact_velocity / np.linalg.norm(case.impact_velocity)
        if case.rigid is None:
            s = (m.x0[p] - m.x0[p].mean(axis=0)) @ axis0
            length = s.max() - s.min()
            self.front_group = p[s > s.max() - 0.3 * length]
            self.rear_group = p[s < s.min() + 0.3 * length]
        # the undeformed mesh's widest radius about the shot line through its centre of mass
        # (frontal_area_ratio's reference)
        elements = case.projectile_element_ids
        mesh_nodes = np.unique(m.conn[elements]) if len(elements) else p
        centre = _onto_symmetry_planes((m.mass[p, None] * m.x0[p]).sum(axis=0) / m.mass[p].sum(), case.symmetry)
        self.initial_frontal_radius = _widest_radius(m.x0[mesh_nodes], centre, axis0)
        self.material_id = m.material.copy()
        self.is_gel = self.material_id == MATERIAL_ID_GEL
        self.element_mass = m.vol0 * m.mat_params[m.material, 0]       # [kg] of the model as built
        self.projectile_element_mass = self.element_mass[case.projectile_element_ids]
        self._pieces_cache: dict | None = None      # _pieces(), keyed by the count of live projectile elements
        self.h: dict[str, list[float]] = {k: [] for k in (
            "time", "bullet_front_z", "bullet_rear_z", "bullet_com_x", "bullet_com_y", "bullet_com_z",
            "bullet_vx", "bullet_vy", "bullet_vz", "bullet_axis_x", "bullet_axis_y", "bullet_axis_z",
            "bullet_wx", "bullet_wy", "bullet_wz", "bullet_kinetic_energy", "bullet_eroded_mass",
            "bullet_fragment_mass", "bullet_outside",
            "energy_kinetic", "energy_internal", "energy_hourglass", "energy_bulk_viscous", "energy_contact",
            "energy_eroded", "energy_shed_kinetic", "energy_external_work", "energy_balance_error", "time_step")}
        self.zone: dict[str, list[float]] = {"time": [], "max_diameter": [], "section_diameter": []}
        names = {i: mat.name for i, mat in enumerate(m.materials)}
        self.writer = ResultWriter(out_dir / "result.vtkhdf", m.x0, m.conn, self.material_id,
                                   scene_json=scene.model_dump(mode="json"), effects=case.effects.as_list())
        outputs = scene.outputs
        self.browser = BrowserExporter(out_dir / "web", m.x0, m.conn, self.material_id, symmetry=case.symmetry,
                                       material_names=names, hidden_faces=case.interface_faces) if outputs.vtp else None
        self.sections: list[dict] = []
        self.depth = 0.0
        self.speed = float(np.linalg.norm(case.impact_velocity))
        self.finish_reason = ""
        self.slow_since: float | None = None
        self.out_since: float | None = None      # first sample with the projectile out of the block (`_outside`)
        # the block's initial box (whole body: a reduced model's cut planes mirrored), for a projectile that
        # leaves through a side face (an oblique shot) as well as through the back
        gel_nodes = np.unique(m.conn[case.gel_element_ids])
        self.block_lo = m.x0[gel_nodes].min(axis=0)
        self.block_hi = m.x0[gel_nodes].max(axis=0)
        if case.symmetry in ("half", "quarter"):
            self.block_lo[1] = -self.block_hi[1]
        if case.symmetry == "quarter":
            self.block_lo[0] = -self.block_hi[0]
        # deepest projectile node inside live gel so far, over the element size (sampled with
        # the histories; solver/analysis/penetration.py) and when/where it was
        self.max_inside = 0.0
        self.max_inside_at: tuple[float, int, int] | None = None
        self._inside_where = np.full(2, -1, dtype=np.int64)

    # ---------------------------------------------------------------------------- sampling
    def next_event(self) -> float:
        upcoming = [self.next_sample, self.next_zone] + [t for t in self.snapshot_times if t > self.last_snapshot_time]
        return max(min(upcoming), 0.0)

    def _live_projectile(self) -> tuple[np.ndarray, np.ndarray]:
        """(nodes, masses) of the projectile's remnant: of the pieces its live elements form, the
        heaviest (solver/analysis/fragments.py). Shed debris (nodes of eroded lead or jacket) and the
        fragments that broke away fly on but are no longer the bullet: a fragment far ahead must not
        count as the bullet's depth, nor a core that left the block as the jacket's exit."""
        nodes = self._pieces()["remnant_nodes"]
        return nodes, self.case.model.mass[nodes]

    def _held_projectile(self) -> tuple[np.ndarray, np.ndarray]:
        """(nodes, masses) that any live projectile element holds: the remnant and its fragments."""
        nodes = self._pieces()["held_nodes"]
        return nodes, self.case.model.mass[nodes]

    def _pieces(self) -> dict:
        """The live projectile's pieces: "remnant" and "fragments" (element ids, heaviest first),
        "remnant_nodes" and "held_nodes" (all the projectile's nodes while it is intact, or once
        nothing is left) and "fragment_mass" [kg, whole body]; found again only when an element
        eroded since the last call (elements only ever erode). A rigid body is one piece."""
        m = self.case.model
        elements = self.case.projectile_element_ids
        live = elements if self.case.rigid is not None else elements[m.alive[elements] > 0]
        if self._pieces_cache is not None and self._pieces_cache["live"] == len(live):
            return self._pieces_cache
        if len(live) in (0, len(elements)):      # intact, or nothing left: all nodes
            remnant, fragments = live, []
            remnant_nodes = held_nodes = self.p_nodes
        else:
            remnant, fragments = remnant_and_fragments(m.conn, live, self.element_mass[live])
            remnant_nodes, held_nodes = np.unique(m.conn[remnant]), np.unique(m.conn[live])
        self._pieces_cache = {
            "live": len(live), "remnant": remnant, "fragments": fragments, "remnant_nodes": remnant_nodes,
            "held_nodes": held_nodes,
            "fragment_mass": float(sum(self.element_mass[f].sum() for f in fragments) * self.factor)}
        return self._pieces_cache

    def _projectile_state(self, live=None):
        m = self.case.model
        p, w = live if live is not None else self._live_projectile()
        mass = w.sum()
        com = (w[:, None] * m.x[p]).sum(axis=0) / mass
        vel = (w[:, None] * m.v[p]).sum(axis=0) / mass
        _onto_symmetry_planes(com, self.case.symmetry)
        _onto_symmetry_planes(vel, self.case.symmetry)
        if self.case.rigid is not None:
            # the body rotation R maps the mesh as built (yaw already applied) to now, so the
            # axis is R times the initial axis, not R's third column (that was the yaw-free axis)
            R = self.case.rigid.state[3:12].reshape(3, 3)
            axis0 = self.case.initial_axis if self.case.initial_axis is not None else np.array([0.0, 0.0, 1.0])
            axis = R @ axis0
            omega = self.case.rigid.state[22:25].copy()
        else:
            axis = _onto_symmetry_planes(m.x[self.front_group].mean(axis=0) - m.x[self.rear_group].mean(axis=0),
                                         self.case.symmetry)
            axis /= max(np.linalg.norm(axis), 1e-300)
            r = m.x[p] - com
            L = (w[:, None] * np.cross(r, m.v[p] - vel)).sum(axis=0)
            inertia = (w[:, None, None] * ((r * r).sum(axis=1)[:, None, None] * np.eye(3)
                                           - r[:, :, None] * r[:, None, :])).sum(axis=0)
            omega = np.linalg.solve(inertia, L)
        return com, vel, axis, omega

    def _kinetic_energy(self) -> float:
        """Kinetic energy [J, whole body] of all the projectile's live pieces, the fragments with the
        remnant: what a fragment carries out of the block is not deposited in the gel."""
        m = self.case.model
        p, w = self._held_projectile()
        return 0.5 * float((w * (m.v[p] ** 2).sum(axis=1)).sum()) * self.factor

    def frontal_area_ratio(self) -> float:
        """Frontal (presented) area of the deformed projectile over its initial one: the widest
        radius of its remnant's nodes (fragments that broke away are not its face), about the line through its centre
        of mass along its velocity, over the same radius of the undeformed mesh at t = 0 (a
        mushroomed V-MAX: ≥ 1.5 in issue #3). Over the mesh's own radius, not the nominal a: the
        BB's faceted sphere mesh puts its widest nodes 2.3 % outside a, which read as a 4.6 %
        larger area on a ball that never deformed (session 18)."""
        m = self.case.model
        com, vel, _, _ = self._projectile_state()
        direction = vel / max(np.linalg.norm(vel), 1e-300)
        if not np.isfinite(direction).all() or np.linalg.norm(vel) == 0.0:
            direction = self.case.impact_velocity / np.linalg.norm(self.case.impact_velocity)
        elements = self.case.projectile_element_ids
        if not (m.alive[elements] > 0).any():
            return 0.0
        radius = _widest_radius(m.x[self._live_projectile()[0]], com, direction)
        return (radius / self.initial_frontal_radius) ** 2

    def sample(self, sim) -> None:
        t = sim.time
        if t + 1e-15 >= self.next_sample:
            self._record_history(sim)
            self.next_sample = t + self.interval
        if t + 1e-15 >= self.next_zone:
            self._record_zone(t)
            self.next_zone = t + self.zone_interval

    def _record_history(self, sim) -> None:
        m = self.case.model
        live = self._live_projectile()
        com, vel, axis, omega = self._projectile_state(live)
        kinetic = self._kinetic_energy()
        z = m.x[live[0], 2]
        a = sim.audit()
        eroded_mass = float(self.projectile_element_mass[m.alive[self.case.projectile_element_ids] <= 0].sum()
                            * self.factor) if self.case.rigid is None else 0.0
        f = self.factor
        for key, value in (("time", sim.time), ("bullet_front_z", z.max()), ("bullet_rear_z", z.min()),
                           ("bullet_com_x", com[0]), ("bullet_com_y", com[1]), ("bullet_com_z", com[2]),
                           ("bullet_vx", vel[0]), ("bullet_vy", vel[1]), ("bullet_vz", vel[2]),
                           ("bullet_axis_x", axis[0]), ("bullet_axis_y", axis[1]), ("bullet_axis_z", axis[2]),
                           ("bullet_wx", omega[0]), ("bullet_wy", omega[1]), ("bullet_wz", omega[2]),
                           ("bullet_kinetic_energy", kinetic), ("bullet_eroded_mass", eroded_mass),
                           ("bullet_fragment_mass", self._pieces()["fragment_mass"]),
                           ("bullet_outside", float(self._outside(live[0]))),
                           ("energy_kinetic", a.kinetic * f), ("energy_internal", a.internal * f),
                           ("energy_hourglass", a.hourglass * f), ("energy_bulk_viscous", a.bulk_viscous * f),
                           ("energy_contact", a.contact * f), ("energy_eroded", a.eroded_internal * f),
                           ("energy_shed_kinetic", a.shed_kinetic * f),
                           ("energy_external_work", a.external_work * f),
                           ("energy_balance_error", a.balance_error), ("time_step", sim.dt)):
            self.h[key].append(float(value))
        inside = deepest_inside(m.x, m.conn, m.vol, m.alive, self.case.gel_element_ids,
                                self._live_projectile_nodes(), self._inside_where)
        if inside > self.max_inside:
            self.max_inside = inside
            self.max_inside_at = (float(sim.time), int(self._inside_where[0]), int(self._inside_where[1]))
        self.depth = max(0.0, float(z.max()))
        self.speed = float(np.linalg.norm(vel))
        if self.speed < STOP_SPEED:
            self.slow_since = sim.time if self.slow_since is None else self.slow_since
        else:
            self.slow_since = None
        if self.h["bullet_outside"][-1] > 0.0:
            self.out_since = sim.time if self.out_since is None else self.out_since
        else:
            self.out_since = None        # (a rebound back into the block)

    def _outside(self, nodes: np.ndarray) -> bool:
        """Every one of the projectile's `nodes` lies beyond the block's back face or outside its sides
        (solver/analysis/trajectory.py: it has left the block). One in front of the front face does not
        count: a projectile that bounces back out of its entry hole rebounded, it did not pass through."""
        x = self.case.model.x[nodes]
        lo, hi = self.block_lo, self.block_hi
        out = ((x[:, 0] < lo[0]) | (x[:, 0] > hi[0]) | (x[:, 1] < lo[1]) | (x[:, 1] > hi[1])
               | (x[:, 2] > hi[2]))
        return bool(out.all())

    def _live_projectile_nodes(self) -> np.ndarray:
        return live_projectile_nodes(self.case)

    def _von_mises(self) -> np.ndarray:
        return self.case.model.von_mises()

    def _record_zone(self, t: float) -> None:
        m = self.case.model
        zone = stressed_zone(m.x, m.conn, self._von_mises(), self.is_gel & (m.alive > 0),
                             0.5 * self.case.block_length, self.case.scene.stressed_zone_threshold_mpa * 1e6)
        self.zone["time"].append(t)
        self.zone["max_diameter"].append(zone.max_diameter)
        self.zone["section_diameter"].append(zone.section_diameter)

    # ---------------------------------------------------------------------------- snapshots
    def snapshot_due(self, t: float) -> bool:
        return any(self.last_snapshot_time < ts <= t + 1e-15 for ts in self.snapshot_times)

    def snapshot(self, sim) -> None:
        m = self.case.model
        fields = set(self.case.scene.outputs.fields)
        displacement = m.x - m.x0
        vm = self._von_mises()
        alive = m.alive > 0
        # the projectile of a rigid model has no elements in the element pass: show it as present
        if self.case.rigid is not None:
            alive = alive.copy()
            alive[self.case.projectile_element_ids] = True
        points = {"displacement": displacement}
        if "velocity" in fields:
            points["velocity"] = m.v.copy()
        cells = {"von_mises": vm, "alive": alive}
        if "pressure" in fields:
            cells["pressure"] = m.pressure.copy()
        if "plastic_strain" in fields:
            cells["plastic_strain"] = m.plastic_strain.copy()
        if self.case.scene.outputs.vtkhdf:
            self.writer.append_snapshot(sim.time, point_arrays=points, cell_arrays=cells)
        if self.browser is not None:
            self.browser.add_snapshot(sim.time, displacement, alive, vm)
        from solver.plots import section_snapshot
        bullet_ids = list(range(1, len(m.materials)))
        self.sections.append(section_snapshot(m.x0, m.conn, self.material_id, bullet_ids, sim.time,
                                              displacement, alive, vm))
        self.last_snapshot_time = sim.time

    # ---------------------------------------------------------------------------- stopping
    def finished(self) -> bool:
        """The projectile stopped (for STOP_TIME), or it left the block and cleared the back face by one length
        or flew EXIT_FLIGHT_TIME since it left, through the back or a side (`_outside`; its exit velocity is
        taken where it left)."""
        h = self.h
        if not h["time"]:
            return False
        if self.slow_since is not None and h["time"][-1] - self.slow_since > STOP_TIME:
            self.finish_reason = "the projectile stopped"
            return True
        if (h["bullet_rear_z"][-1] > self.case.block_length + self.case.projectile.info.length
                or (self.out_since is not None and h["time"][-1] - self.out_since >= EXIT_FLIGHT_TIME)):
            self.finish_reason = "the projectile left the block"
            return True
        return False

    # ---------------------------------------------------------------------------- the end
    def finish(self, sim, timings: dict, provenance: dict) -> dict:
        case = self.case
        scene = case.scene
        L = case.block_length
        h = {k: np.asarray(v) for k, v in self.h.items()}
        units = {k: ("s" if k in ("time", "time_step") else "m" if k.startswith("bullet_") and k[-2:] in ("_z", "_x", "_y")
                     and "axis" not in k else "1" if "axis" in k or k == "energy_balance_error"
                     else "m/s" if k in ("bullet_vx", "bullet_vy", "bullet_vz") else "rad/s" if k.startswith("bullet_w")
                     else "kg" if k in ("bullet_eroded_mass", "bullet_fragment_mass")
                     else "1" if k == "bullet_outside" else "J") for k in h}
        velocity = np.stack([h["bullet_vx"], h["bullet_vy"], h["bullet_vz"]], axis=1)
        axis = np.stack([h["bullet_axis_x"], h["bullet_axis_y"], h["bullet_axis_z"]], axis=1)
        traj = analyse_trajectory(h["time"], h["bullet_front_z"], velocity, axis, L, rear_z=h["bullet_rear_z"],
                                  outside=h["bullet_outside"])
        zone_t = np.asarray(self.zone["time"])
        zone_max = np.asarray(self.zone["max_diameter"])
        zone_mid = np.asarray(self.zone["section_diameter"])
        m = case.model
        edges = np.arange(0.0, L + 1e-12, max(case.fine_size, L / 200))
        channel = permanent_channel(m.x0, m.conn, m.alive > 0, self.is_gel, edges, case.symmetry)
        bin_width = max(2 * case.fine_size, 2e-3)
        depth_edges, dedx = energy_deposit_profile(np.clip(h["bullet_front_z"], 0, None), h["bullet_kinetic_energy"],
                                                   bin_width, max_depth=L)
        self.writer.write_histories({k: v for k, v in h.items()}, units=units)
        self.writer.write_analysis({"stressed_zone_time": zone_t, "stressed_zone_max_diameter": zone_max,
                                    "stressed_zone_section_diameter": zone_mid, "channel_depth": channel.depth,
                                    "channel_equivalent_radius": channel.equivalent_radius,
                                    "energy_deposit_depth": depth_edges, "energy_deposit_dEdx": dedx},
                                   units={"stressed_zone_time": "s", "stressed_zone_max_diameter": "m",
                                          "stressed_zone_section_diameter": "m", "channel_depth": "m",
                                          "channel_equivalent_radius": "m", "energy_deposit_depth": "m",
                                          "energy_deposit_dEdx": "J/m"})
        self.writer.write_provenance(provenance)
        self.writer.close()
        files = self._plots(traj, zone_t, zone_max, zone_mid, depth_edges, dedx)
        after_contact = h["time"] >= (traj.contact_time if np.isfinite(traj.contact_time) else 0.0)
        speed = np.linalg.norm(velocity, axis=1)
        ke = h["bullet_kinetic_energy"]
        max_yaw = float(np.nanmax(traj.yaw_deg))
        headline = {
            "exited": traj.exited,
            # the remnant's (its heaviest piece, solver/analysis/fragments.py); a remnant stuck in the
            # back face reaches no deeper than the block
            "depth_of_penetration_mm": None if traj.exited else _r(min(traj.stopping_depth, L) * 1e3, 1),
            "max_depth_mm": _r(min(traj.max_depth, L) * 1e3, 1),
            "exit_velocity_m_s": _r(traj.exit_speed, 1) if traj.exited else None,
            "exit_face": traj.exit_face,
            "exit_time_ms": _r(traj.exit_time * 1e3, 4) if traj.exited else None,
            "impact_velocity_m_s": scene.impact_velocity_m_s,
            "time_in_gelatin_ms": _r((traj.exit_time if traj.exited else h["time"][-1] - traj.contact_time) * 1e3, 4),
            "neck_length_mm": _r(traj.neck_length * 1e3, 1) if np.isfinite(traj.neck_length) else None,
            "max_yaw_deg": _r(max_yaw, 1),
            # what this preset's result cannot be trusted for (solver/presets.py, from the measured studies)
            "accuracy_cautions": accuracy_cautions(scene.preset, max_yaw > TUMBLE_YAW_DEG),
            "max_stressed_zone_diameter_mm": _r(float(zone_max.max()) * 1e3 if len(zone_max) else 0.0, 1),
            "energy_deposited_J": _r(float(ke[0] - ke[-1]), 2),
            "eroded_projectile_mass_fraction": _r(float(h["bullet_eroded_mass"][-1] / case.projectile.info.mass), 5),
            **self._fragments_headline(),
            "max_energy_balance_error": _r(float(np.abs(h["energy_balance_error"]).max()), 5),
            # the most energy the contact had put in (its booked energy below zero) over the initial
            # energy: the balance counts contact work as an energy of the system (as LS-DYNA counts
            # sliding energy), so it cannot see energy a contact creates; a perfectly plastic
            # kinematic contact only takes energy (solver/contact/kinematic.py)
            "contact_energy_created_fraction": _r(max(0.0, -float(h["energy_contact"].min()))
                                                  / max(abs(sim.initial_energy * self.factor), 1e-300), 5),
            "hourglass_to_internal_energy": _r(float(h["energy_hourglass"][-1] / max(h["energy_internal"][-1], 1e-300)), 4),
            # the same against all internal work done, including what eroded elements held (booked
            # as eroded energy when they fail): the gate of issues #3/#8, as the gel's internal
            # energy lives mostly in the channel elements that erode
            "hourglass_to_internal_work": _r(float(h["energy_hourglass"][-1]
                                                  / max(h["energy_internal"][-1] + h["energy_eroded"][-1], 1e-300)), 4),
            # issue #3/#8: projectile nodes inside live gel elements, depth over the element size
            # (geometric, every history sample); the contact's own pair-depth proxy beside it
            "max_penetration_to_element_size": _r(self.max_inside, 4),
            "max_penetration_at": None if self.max_inside_at is None else {
                "time_ms": _r(self.max_inside_at[0] * 1e3, 4), "node": self.max_inside_at[1],
                "element": self.max_inside_at[2]},
            "max_contact_pair_depth_to_face_size": _r(sim.max_penetration_ratio, 4),
        }
        if not traj.exited and not (traj.speed < DEFAULT_STOP_SPEED).any():
            # neither stopped nor out when the run ended (a scene's end_time_ms, or the cap on the
            # extended end time, solver/run.py): the depth above is a lower bound
            headline["speed_at_end_m_s"] = _r(float(traj.speed[-1]), 1)
        if case.rigid is None:
            headline["frontal_area_ratio"] = _r(self.frontal_area_ratio(), 3)
        if case.rigid is not None:
            headline["rigid_check"] = rigid_assumption_check(case.projectile.info, h["time"], velocity,
                                                             np.nan_to_num(traj.yaw_deg))
        step = max(1, len(h["time"]) // 2000)
        t0 = traj.contact_time if np.isfinite(traj.contact_time) else 0.0
        zone_on_h = lambda arr: np.interp(h["time"][::step], zone_t, arr) if len(zone_t) else np.zeros(len(h["time"][::step]))  # noqa: E731
        summary = {
            "headline": headline,
            "histories": {
                "time_ms": _list((h["time"][::step] - t0) * 1e3, 5),
                "depth_mm": _list(np.clip(h["bullet_front_z"][::step], 0, None) * 1e3, 3),
                "speed_m_s": _list(speed[::step], 2),
                "yaw_deg": _list(np.nan_to_num(traj.yaw_deg[::step]), 2),
                "stressed_zone_diameter_mm": _list(zone_on_h(zone_max) * 1e3, 2),
                "stressed_zone_section_diameter_mm": _list(zone_on_h(zone_mid) * 1e3, 2),
                "kinetic_energy_J": _list(ke[::step], 4),
                "energy_balance_error": _list(h["energy_balance_error"][::step], 5),
            },
            "energy_deposit": {"depth_mm": _list(depth_edges * 1e3, 2), "dE_dx_J_per_cm": _list(dedx * 1e-2, 4)},
            "stressed_zone": {"threshold_MPa": scene.stressed_zone_threshold_mpa, "section_depth_mm": L / 2 * 1e3},
            "channel": {"depth_mm": _list(channel.depth * 1e3, 2),
                        "equivalent_radius_mm": _list(channel.equivalent_radius * 1e3, 3)},
            "effects": [{**d, "on": d["value"] not in (False, "off")} for d in case.effects.as_list()],
            "model": {"extent": case.symmetry, "elements": m.n_elements, "nodes": m.n_nodes,
                      "element_size_mm": case.fine_size * 1e3, "preset": scene.preset,
                      "rigid_projectile": case.rigid is not None,
                      # far-field z coarsening (solver/mesh/block.py): hanging nodes tied to coarser columns
                      "tied_nodes": int(len(m.tie_slaves))},
            "files": files,
            "timings": timings,
        }
        return summary

    def _fragments_headline(self, listed: int = 5) -> dict:
        """The pieces that broke away from the remnant at the end of the run: how many and how heavy
        in all, and the heaviest `listed` of them each with its mass, speed, depth reached (its front,
        within the block), whether it left the block (every node past the back face or outside a side
        face, as for the remnant: `_outside`) and through which face. Counts are of the model's part (a fragment
        off the axis of a quarter model stands for four); masses are of the whole body."""
        m = self.case.model
        L = self.case.block_length
        pieces = self._pieces()
        fragments = pieces["fragments"]
        listing = []
        for elements in fragments[:listed]:
            nodes = np.unique(m.conn[elements])
            w = m.mass[nodes]
            z = m.x[nodes, 2]
            speed = float(np.linalg.norm((w[:, None] * m.v[nodes]).sum(axis=0) / w.sum()))
            exited = self._outside(nodes)
            listing.append({"mass_g": _r(float(self.element_mass[elements].sum()) * self.factor * 1e3, 4),
                            "speed_m_s": _r(speed, 1), "depth_mm": _r(min(max(float(z.max()), 0.0), L) * 1e3, 1),
                            # the remnant's test (through the back or a side face): until session 26 a
                            # fragment counted as out only past the back face
                            "exited": exited, "exit_face": (None if not exited else
                                                            "back" if float(z.min()) > self.block_hi[2] else "side")})
        return {"fragment_count": len(fragments),
                "fragment_mass_fraction": _r(pieces["fragment_mass"] / self.case.projectile.info.mass, 5),
                "fragments": listing}

    def _plots(self, traj, zone_t, zone_max, zone_mid, depth_edges, dedx) -> list[dict]:
        files = [{"name": "result.vtkhdf", "role": "result", "description": "temporal VTKHDF result for ParaView"}]
        if self.browser is not None:
            files.append({"name": "web/manifest.json", "role": "manifest", "description": "browser surfaces and sections"})
        if not self.case.scene.outputs.plots:
            return files
        from solver import plots
        p = self.out_dir / "plots"
        L = self.case.block_length
        label = self.case.projectile.info.name
        t = traj.time
        scene = self.case.scene
        figures = {
            "depth_vs_time": lambda: plots.plot_depth_vs_time(t, traj.depth, L, label),
            "velocity_and_yaw": lambda: plots.plot_velocity_and_yaw(
                t, traj.speed, np.nan_to_num(traj.yaw_deg), exit_time_s=traj.exit_time if traj.exited else None),
            "stressed_zone": lambda: plots.plot_stressed_zone(
                zone_t - traj.contact_time if np.isfinite(traj.contact_time) else zone_t, zone_max, zone_mid, 0.5 * L,
                scene.stressed_zone_threshold_mpa * 1e6, label),
        }
        if len(depth_edges):
            figures["energy_deposit"] = lambda: plots.plot_energy_deposit(depth_edges, dedx, label, L)
        if self.sections:
            chosen = self.sections if len(self.sections) <= 4 else [self.sections[i] for i in
                                                                   np.linspace(0, len(self.sections) - 1, 4).astype(int)]
            figures["section_maps"] = lambda: plots.plot_section_maps(
                chosen, L, self.case.block_half_width, mirror_x=self.case.symmetry == "quarter", label=label)
        # the section maps, the dearest figure (about as dear as the other four), are drawn beside them
        for path in plots.save_figures(figures, p, forked=("section_maps",)):
            files.append({"name": f"plots/{path.name}", "role": "plot", "description": path.stem.replace("_", " ")})
        return files


def rigid_assumption_check(info, time, velocity, yaw_deg, smoothing_s: float = 5e-6) -> dict:
    """A rigid projectile's own check that it should not have deformed: the peak mean pressure
    on its presented area, |m dv/dt| / A(yaw) with A = πa²|cos ψ| + d·l|sin ψ| (nose-on disc to
    side-on silhouette), against the yield of the softest material the gel touches. dv/dt is
    taken over `smoothing_s` (the contact force rings at the mesh scale). A ratio near or
    above 1 means the run should be repeated with effects.rigid_projectile = false."""
    from solver.effects import softest_yield
    yield_stress, material = softest_yield(info.exposed_materials or info.materials)
    t = np.asarray(time)
    if len(t) < 3 or not math.isfinite(yield_stress):
        return {"peak_mean_pressure_MPa": None, "yield_MPa": None, "material": material, "ratio": None,
                "holds": True, "peak_time_ms": None}
    # a run shorter than the smoothing window (a user's end_time_ms of a few samples) is taken whole
    lag = min(max(1, int(round(smoothing_s / max(np.median(np.diff(t)), 1e-12)))), len(t) - 1)
    dv = np.linalg.norm(velocity[lag:] - velocity[:-lag], axis=1)
    accel = dv / np.maximum(t[lag:] - t[:-lag], 1e-300)
    psi = np.radians(0.5 * (yaw_deg[lag:] + yaw_deg[:-lag]))
    a = 0.5 * info.diameter
    area = math.pi * a * a * np.abs(np.cos(psi)) + info.diameter * info.length * np.abs(np.sin(psi))
    pressure = info.mass * accel / area
    at = int(np.argmax(pressure))
    peak = float(pressure[at])
    ratio = peak / yield_stress
    # when: an entry transient (the 7N6 preview peaks at 9 us, 380 MPa on its nose, where the planner's
    # steady N rho v^2 says 29 MPa) reads differently from a peak deep in the block
    return {"peak_mean_pressure_MPa": _r(peak / 1e6, 2), "yield_MPa": _r(yield_stress / 1e6, 1),
            "material": material, "ratio": _r(ratio, 3), "holds": bool(ratio < 1.0),
            "peak_time_ms": _r(0.5 * (t[at] + t[at + lag]) * 1e3, 4)}


def _r(value, digits):
    if value is None or not np.isfinite(value):
        return None
    return round(float(value), digits)


def _list(arr, digits):
    return [round(float(v), digits) for v in np.asarray(arr)]
