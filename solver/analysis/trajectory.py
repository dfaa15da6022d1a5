"""Bullet trajectory in the gelatin block from the solver's time histories.

Measures (seed paper Fig. 5 and the 7N6 discussion):

* penetration depth vs time: z of the bullet's leading point (largest z of any bullet node), never
  below 0 (the front face), so a bullet that tumbles keeps the depth its front has reached at that time;
* speed vs time: |v| of the bullet's centre of mass;
* yaw vs time: the angle between the bullet axis (tail -> nose) and the velocity, 0..180 degrees
  (180 = travelling base first, the 7N6 "turn of almost 180 degrees");
* neck length: the depth at which yaw first exceeds 10 degrees (Korac et al. 2001: the 7N6 "neck" of
  minimal disruption over the first 8-11 cm), linearly interpolated between samples;
* exit: the bullet's rear (smallest z of any bullet node) passes the back face z = L -> exit time and
  exit speed; or, when `outside` is given (per sample: every bullet node beyond the back face or outside a
  side face, solver/case_recorder.py), the first sample wholly outside comes before the rear crosses the back
  face -> it left through a side (an oblique shot: the 45 deg hard case's 7N6 left the 150 mm wide block's side
  at 0.18 ms and 306 m/s, and crossed the plane z = L in the air 2.8 ms later, which was taken as its exit);
  otherwise the stopping depth (where the speed first falls below `stop_speed`, or the final depth if it
  never does).

Times are measured from the first contact (leading point reaches z = 0) when `relative_to_contact`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NECK_YAW_DEG = 10.0
DEFAULT_STOP_SPEED = 5.0  # m/s: well below anything that still opens a channel, well above solver noise

# Names the solver writes under /woundsim/histories (vectors split into components, 1-D datasets).
HISTORY_KEYS = {
    "time": "time",
    "front_z": "bullet_front_z",
    "rear_z": "bullet_rear_z",
    "outside": "bullet_outside",
    "com_z": "bullet_com_z",
    "velocity": ("bullet_vx", "bullet_vy", "bullet_vz"),
    "axis": ("bullet_axis_x", "bullet_axis_y", "bullet_axis_z"),
    "kinetic_energy": "bullet_kinetic_energy",
}


def yaw_angle_deg(axis: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Angle between bullet axis and velocity per sample, degrees in [0, 180]; nan where v = 0."""
    axis = np.asarray(axis, float)
    velocity = np.asarray(velocity, float)
    norm = np.linalg.norm(axis, axis=-1) * np.linalg.norm(velocity, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("...k,...k->...", axis, velocity) / norm
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def first_crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """x where y first rises above `level` (linear interpolation); nan if it never does."""
    above = np.flatnonzero(y > level)
    if len(above) == 0:
        return float("nan")
    i = above[0]
    if i == 0:
        return float(x[0])
    frac = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(x[i - 1] + frac * (x[i] - x[i - 1]))


@dataclass
class Trajectory:
    """Per-sample arrays and summary numbers (SI: s, m, m/s, degrees for angles)."""
    time: np.ndarray
    depth: np.ndarray
    speed: np.ndarray
    yaw_deg: np.ndarray
    contact_time: float
    neck_length: float          # nan: yaw never exceeded 10 degrees
    exited: bool
    exit_time: float            # nan unless exited
    exit_speed: float           # nan unless exited
    exit_face: str | None       # "back" or "side"; None unless exited
    stopping_depth: float       # nan if exited
    max_depth: float


def analyse_trajectory(time, front_z, velocity, axis, block_length: float, rear_z=None, outside=None,
                       stop_speed: float = DEFAULT_STOP_SPEED, relative_to_contact: bool = True) -> Trajectory:
    """Trajectory measures from histories; `velocity`/`axis` are (n, 3), the rest (n,).

    Without `rear_z` the exit test uses the leading point, which reports the exit slightly early
    (by one bullet length / speed); pass the rear for the exact definition.
    """
    time = np.asarray(time, float)
    front_z = np.asarray(front_z, float)
    velocity = np.asarray(velocity, float)
    speed = np.linalg.norm(velocity, axis=1)
    yaw = yaw_angle_deg(axis, velocity)
    depth = np.clip(front_z, 0.0, None)

    contact_time = float(time[0]) if front_z[0] >= 0.0 else first_crossing(time, front_z, 0.0)
    t = time - contact_time if relative_to_contact and np.isfinite(contact_time) else time

    in_block = front_z >= 0.0
    neck = first_crossing(depth[in_block], np.nan_to_num(yaw[in_block]), NECK_YAW_DEG) if in_block.any() else float("nan")

    rear = front_z if rear_z is None else np.asarray(rear_z, float)
    exit_time = first_crossing(t, rear, block_length)
    exit_face = "back" if np.isfinite(exit_time) else None
    if outside is not None:
        # wholly outside after the first contact (before it, the bullet is in front of the block)
        out = np.flatnonzero((np.asarray(outside, float) > 0.0) & (np.maximum.accumulate(front_z) >= 0.0))
        if len(out) and not (exit_face == "back" and exit_time <= t[out[0]]):
            exit_time, exit_face = float(t[out[0]]), "side"
    exited = bool(np.isfinite(exit_time))
    if exited:
        exit_speed = float(np.interp(exit_time, t, speed))
        stopping_depth = float("nan")
    else:
        exit_speed = float("nan")
        slow = np.flatnonzero(in_block & (speed < stop_speed))
        stopping_depth = float(depth[slow[0]] if len(slow) else depth[-1])
    return Trajectory(time=t, depth=depth, speed=speed, yaw_deg=yaw, contact_time=contact_time,
                      neck_length=neck, exited=exited, exit_time=exit_time, exit_speed=exit_speed, exit_face=exit_face,
                      stopping_depth=stopping_depth, max_depth=float(depth.max()))


def trajectory_from_histories(histories: dict, block_length: float, **kwargs) -> Trajectory:
    """`analyse_trajectory` on the history names of HISTORY_KEYS (as read by `read_result`)."""
    k = HISTORY_KEYS
    stack = lambda names: np.stack([histories[n] for n in names], axis=1)  # noqa: E731
    return analyse_trajectory(histories[k["time"]], histories[k["front_z"]], stack(k["velocity"]),
                              stack(k["axis"]), block_length, rear_z=histories.get(k["rear_z"]),
                              outside=histories.get(k["outside"]), **kwargs)
