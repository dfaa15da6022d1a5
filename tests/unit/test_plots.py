"""Report figures render from synthetic data, to PNG and SVG, with unit-bearing labels."""
import numpy as np
import pytest

from solver import plots
from synthetic_mesh import block_mesh, centroids

L = 0.25


def synthetic_case(scale=1.0):
    t = np.linspace(0, 0.6e-3, 121)
    depth = np.minimum(800 * t, 0.3)
    speed = 900 - 1100 * t * 1e3 * scale
    yaw = np.clip((depth - 0.1) * 900, 0, 175)
    d_max = 0.06 * scale * (1 - np.exp(-t / 1.5e-4))
    return t, depth, speed, yaw, d_max, 0.7 * d_max


def section_snapshots():
    """Half model: gelatin (1) with an eroded track behind a 'bullet' (2) made of track elements."""
    nodes, elements = block_mesh((-0.04, 0.04), (0, 0.01), (0, L), (32, 2, 100))
    c = centroids(nodes, elements)
    r = np.abs(c[:, 0])
    material = np.ones(len(elements), int)
    snaps = []
    for time_s, tip in ((0.05e-3, 0.04), (0.3e-3, 0.2)):
        bullet = (c[:, 2] < tip) & (c[:, 2] > tip - 0.025) & (r < 0.003)
        material_now = np.where(bullet, 2, material)
        alive = (material_now == 2) | ((material_now == 1) & ~((c[:, 2] < tip - 0.025) & (r < 0.004)))
        vm = 0.25e6 * np.exp(-r / 0.01) * np.exp(-np.abs(c[:, 2] - tip) / 0.05)
        snaps.append(plots.section_snapshot(nodes, elements, material_now, {2}, time_s,
                                            np.zeros_like(nodes), alive, vm))
    return snaps


@pytest.fixture
def case():
    return synthetic_case()


def check_saved(paths):
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_time_series_figures(tmp_path, case):
    t, depth, speed, yaw, d_max, d_mid = case
    fig = plots.plot_depth_vs_time(t, depth, block_length_m=L, label="7N6")
    assert "(mm)" in fig.axes[0].get_ylabel() and "(ms)" in fig.axes[0].get_xlabel()
    check_saved(plots.save_figure(fig, tmp_path / "depth"))
    fig = plots.plot_stressed_zone(t, d_max, d_mid, z_section_m=L / 2, threshold_pa=0.198e6, label="7N6")
    assert len(fig.axes[0].get_legend().get_texts()) == 2
    check_saved(plots.save_figure(fig, tmp_path / "stressed_zone"))
    fig = plots.plot_velocity_and_yaw(t, speed, yaw, neck_time_s=0.16e-3, exit_time_s=0.35e-3)
    assert "m/s" in fig.axes[0].get_ylabel() and "degrees" in fig.axes[1].get_ylabel()
    check_saved(plots.save_figure(fig, tmp_path / "velocity_yaw"))


def test_energy_and_compare(tmp_path, case):
    depth = np.linspace(0.005, 0.245, 49)
    dedx = 2000 + 8000 * np.exp(-((depth - 0.15) / 0.03) ** 2)
    fig = plots.plot_energy_deposit(depth, dedx, block_length_m=L)
    assert "J per cm" in fig.axes[0].get_ylabel()
    assert fig.axes[0].get_lines()[0].get_ydata().max() == pytest.approx(100.0, rel=1e-3)  # J/m -> J/cm
    check_saved(plots.save_figure(fig, tmp_path / "energy"))
    t, *_, d_max, _ = case
    fig = plots.compare({"7N6": (t, d_max), "V-MAX": (t, 1.25 * d_max)},
                        "Width of the over-stressed gelatin: 7N6 vs V-MAX",
                        "Time since the bullet hit the gelatin (ms)", "Diameter (mm)", plots.MS, plots.MM)
    assert [x.get_text() for x in fig.axes[0].get_legend().get_texts()] == ["7N6", "V-MAX"]
    check_saved(plots.save_figure(fig, tmp_path / "compare"))


def test_section_maps(tmp_path):
    snaps = section_snapshots()
    fig = plots.plot_section_maps(snaps, block_length_m=L, block_half_width_m=0.04, label="7N6")
    assert len(fig.axes) == 3  # two maps and the colour bar
    assert "MPa" in fig.axes[-1].get_ylabel()
    assert fig.axes[0].get_aspect() == 1.0
    check_saved(plots.save_figure(fig, tmp_path / "section"))


def test_save_figures_draws_the_forked_ones_in_a_copy_of_the_process(tmp_path, case):
    """save_figures: the figures named `forked` are made in a forked copy (another pid) while this
    process makes the others; every file comes back in the makers' order, PNG and SVG, and the files are
    those save_figure writes (same PNG bytes)."""
    import os
    t, depth, speed, yaw, d_max, d_mid = case
    made_in = tmp_path / "pids"
    made_in.mkdir()

    def maker(stem, make):
        def wrapped():
            (made_in / stem).write_text(str(os.getpid()))
            return make()
        return wrapped

    makers = {"depth": maker("depth", lambda: plots.plot_depth_vs_time(t, depth, block_length_m=L)),
              "sections": maker("sections", lambda: plots.plot_section_maps(section_snapshots(), L, 0.04)),
              "speed": maker("speed", lambda: plots.plot_velocity_and_yaw(t, speed, yaw))}
    paths = plots.save_figures(makers, tmp_path / "figures", forked=("sections",))
    assert [p.name for p in paths] == ["depth.png", "depth.svg", "sections.png", "sections.svg",
                                       "speed.png", "speed.svg"]
    assert all(p.stat().st_size > 1000 for p in paths)
    pids = {stem: int((made_in / stem).read_text()) for stem in makers}
    assert pids["depth"] == pids["speed"] == os.getpid()
    assert pids["sections"] != os.getpid()
    serial = plots.save_figure(plots.plot_section_maps(section_snapshots(), L, 0.04), tmp_path / "serial")
    assert serial[0].read_bytes() == (tmp_path / "figures" / "sections.png").read_bytes()


def test_save_figures_draws_here_what_the_copy_failed_to_draw(tmp_path, case):
    """A forked figure whose copy fails (here: its maker raises in any process but this one) is drawn by
    this process after the others, so the case still gets every file."""
    import os
    t, depth, speed, yaw, d_max, d_mid = case
    parent = os.getpid()

    def fails_in_a_copy():
        if os.getpid() != parent:
            raise RuntimeError("the copy cannot draw")
        return plots.plot_depth_vs_time(t, depth, block_length_m=L)

    paths = plots.save_figures({"speed": lambda: plots.plot_velocity_and_yaw(t, speed, yaw),
                                "depth": fails_in_a_copy}, tmp_path, forked=("depth",))
    assert [p.name for p in paths] == ["speed.png", "speed.svg", "depth.png", "depth.svg"]
    assert all(p.stat().st_size > 1000 for p in paths)
