"""Trajectory measures on synthetic histories with known answers."""
import numpy as np
import pytest

from solver.analysis.trajectory import analyse_trajectory, trajectory_from_histories, yaw_angle_deg

L = 0.25            # block length, m
V0 = 800.0          # m/s
BULLET = 0.025      # bullet length, m
START = -0.01       # tip 10 mm before the front face at t=0


def straight_shot(neck=0.10, yaw_rate_deg_per_m=400.0, n=2001):
    """Constant speed along +z; axis starts to turn at depth `neck` (yaw grows linearly with depth)."""
    t = np.linspace(0, 0.6e-3, n)
    front = START + V0 * t
    depth = np.clip(front, 0, None)
    yaw = np.radians(np.clip(depth - neck, 0, None) * yaw_rate_deg_per_m)
    yaw = np.minimum(yaw, np.pi)
    axis = np.stack([np.sin(yaw), np.zeros_like(yaw), np.cos(yaw)], axis=1)
    velocity = np.tile([0.0, 0.0, V0], (n, 1))
    return t, front, velocity, axis


def test_yaw_angle_covers_0_to_180_degrees():
    v = np.array([[0, 0, 1.0]] * 3)
    axis = np.array([[0, 0, 2.0], [1, 0, 0], [0, 0, -1]])
    np.testing.assert_allclose(yaw_angle_deg(axis, v), [0, 90, 180])


def test_neck_length_contact_time_and_exit():
    t, front, velocity, axis = straight_shot()
    tr = analyse_trajectory(t, front, velocity, axis, L, rear_z=front - BULLET)
    assert tr.contact_time == pytest.approx(-START / V0, rel=1e-9)
    assert tr.neck_length == pytest.approx(0.10 + 10 / 400.0, abs=1e-3)  # yaw reaches 10 deg 25 mm later
    assert tr.exited
    # the rear passes z = L when the tip is at L + bullet length; time measured from contact
    assert tr.exit_time == pytest.approx((L + BULLET) / V0, rel=1e-4)
    assert tr.exit_speed == pytest.approx(V0)
    assert np.isnan(tr.stopping_depth)
    assert tr.time[0] == pytest.approx(START / V0)
    np.testing.assert_allclose(tr.speed, V0)
    assert tr.depth.min() == 0.0


def test_stopping_depth_when_the_bullet_stays_in_the_block():
    t = np.linspace(0, 1e-3, 4001)
    decel = V0 / 0.5e-3                      # stops after 0.5 ms
    speed = np.clip(V0 - decel * t, 0, None)
    front = np.where(t < 0.5e-3, V0 * t - 0.5 * decel * t**2, V0**2 / (2 * decel))
    velocity = np.stack([0 * t, 0 * t, speed], axis=1)
    axis = np.tile([0, 0, 1.0], (len(t), 1))
    tr = analyse_trajectory(t, front, velocity, axis, block_length=1.0, rear_z=front - BULLET)
    assert not tr.exited and np.isnan(tr.exit_time)
    assert tr.stopping_depth == pytest.approx(V0**2 / (2 * decel), rel=1e-3)  # 0.2 m
    assert np.isnan(tr.neck_length)  # never yawed


def test_from_histories_uses_the_documented_names():
    t, front, velocity, axis = straight_shot()
    h = {"time": t, "bullet_front_z": front, "bullet_rear_z": front - BULLET,
         **{f"bullet_v{c}": velocity[:, i] for i, c in enumerate("xyz")},
         **{f"bullet_axis_{c}": axis[:, i] for i, c in enumerate("xyz")}}
    tr = trajectory_from_histories(h, L)
    assert tr.exited and tr.neck_length == pytest.approx(0.125, abs=1e-3)


def test_a_bullet_that_leaves_through_a_side_exits_there_not_where_it_crosses_the_back_plane_in_the_air():
    # an oblique shot: out of the block's side at 0.2 ms, across the plane z = L in free flight later
    t, front, velocity, axis = straight_shot()
    outside = (t >= 0.2e-3).astype(float)
    tr = analyse_trajectory(t, front, velocity, axis, L, rear_z=front - BULLET, outside=outside)
    assert tr.exited and tr.exit_face == "side"
    assert tr.exit_time == pytest.approx(0.2e-3 + START / V0, abs=1e-6)      # from the first contact
    assert tr.exit_speed == pytest.approx(V0)


def test_the_outside_flag_keeps_a_back_face_exit_where_the_rear_crossed():
    t, front, velocity, axis = straight_shot()
    rear = front - BULLET
    outside = (rear > L).astype(float)                       # wholly beyond the back face, nothing else
    tr = analyse_trajectory(t, front, velocity, axis, L, rear_z=rear, outside=outside)
    assert tr.exit_face == "back"
    assert tr.exit_time == pytest.approx((L + BULLET) / V0, rel=1e-4)        # interpolated as without the flag
    # outside before the first contact (in front of the block) is not an exit
    early = np.where(front < 0.0, 1.0, outside)
    assert analyse_trajectory(t, front, velocity, axis, L, rear_z=rear, outside=early).exit_face == "back"
