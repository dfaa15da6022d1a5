"""Projectile meshes: mass, centre of mass and inertia against the documented and analytic values."""

import math
import subprocess
import sys

import numpy as np
import pytest

from solver.mesh import box, write_hex_mesh
from solver.projectiles import build_body, build_projectile, mass_properties, projectile_outline
from solver.projectiles.build import revolved_body_from_scene
from solver.projectiles.library import body_7n6, body_vmax, part_densities
from solver.projectiles.mass import element_moments
from solver.projectiles.outline import outline_svg_paths
from solver.projectiles.profile import ProfileLayer, ProfileSegment, RevolvedBody, design_mass_properties
from solver.reference.materials import LIBRARY as MATERIALS
from solver.reference.projectiles import CATALOGUE
from solver.scene import MeshFileProjectile, ProfileRegion, RevolvedProjectile, SphereProjectile

TOL = 0.02          # the brief: within 2 % of the documented values
PRESETS = (2, 3, 4)  # preview, standard, fine elements per radius (reference = 6 is slower)
BULLETS = ("7n6", "vmax-5.45")


def rel(a, b):
    return abs(a / b - 1.0)


# ------------------------------------------------------------------------------ integrator

def test_gauss_3_is_exact_for_distorted_hexes_and_2_is_not():
    mesh = box(2, 2, 2, 1.0, 1.0, 1.0, perturb=0.25, seed=3)
    v3, s3, j3 = element_moments(mesh, order=3)
    v4, s4, j4 = element_moments(mesh, order=4)
    v2, s2, j2 = element_moments(mesh, order=2)
    np.testing.assert_allclose(v3, mesh.element_volumes(), rtol=1e-12)
    np.testing.assert_allclose(v3, v4, rtol=1e-12)
    np.testing.assert_allclose(s3, s4, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(j3, j4, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(v2, v4, rtol=1e-12)         # mass and first moment: 2 points suffice
    np.testing.assert_allclose(s2, s4, rtol=1e-12, atol=1e-15)
    assert np.abs(j2 - j4).max() > 1e-8 * np.abs(j4).max()  # second moment: 2 points do not


def test_box_inertia_closed_form():
    a, b, c, rho = 0.3, 0.2, 0.1, 7000.0
    mesh = box(3, 2, 2, a, b, c)
    mp = mass_properties(mesh, {mesh.region_names[0]: rho})
    m = rho * a * b * c
    assert mp.mass == pytest.approx(m, rel=1e-12)
    np.testing.assert_allclose(mp.center_of_mass, [a / 2, b / 2, c / 2], rtol=1e-12)
    np.testing.assert_allclose(np.diag(mp.inertia), [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12,
                                                      m * (a * a + b * b) / 12], rtol=1e-10)


@pytest.mark.parametrize("n", PRESETS)
def test_solid_cylinder_against_closed_form(n):
    r, length, rho = 2.8e-3, 20e-3, 7896.0
    body = RevolvedBody("cyl", (ProfileSegment(-length, 0.0, (ProfileLayer(r, "bar"),)),), {"bar": "steel-1006"})
    mp = build_body(body, n).mass_properties
    m = rho * math.pi * r * r * length
    assert rel(mp.mass, m) < 1e-9                      # area-preserving radii: exact for a cylinder
    assert rel(mp.center_of_mass[2], -length / 2) < 1e-9
    assert rel(mp.axial_inertia, m * r * r / 2) < TOL
    assert rel(mp.transverse_inertia, m * (3 * r * r + length * length) / 12) < TOL


# ------------------------------------------------------------------------------ library

@pytest.mark.parametrize("n", PRESETS)
@pytest.mark.parametrize("pid", tuple(CATALOGUE))
def test_library_mass_properties_within_2_percent(pid, n):
    p = build_projectile(pid, n, "full")
    p.mesh.validate()
    mp, design = p.mass_properties, p.design
    assert rel(mp.mass, p.info.mass) < TOL                         # documented mass
    length = p.info.length
    # CoM behind the nose within 2 % of its distance (bullets) or of the length (spheres: the
    # volume-corrected cube-sphere's pole stands up to 2.3 % of the radius proud)
    scale = abs(design.com_z) if p.info.kind == "bullet" else length
    assert abs(mp.center_of_mass[2] - design.com_z) < TOL * scale
    assert np.abs(mp.center_of_mass[:2]).max() < 1e-9 * length      # on the axis
    assert rel(mp.axial_inertia, design.axial_inertia) < TOL
    assert rel(mp.transverse_inertia, design.transverse_inertia) < TOL
    off = mp.inertia - np.diag(np.diag(mp.inertia))
    assert np.abs(off).max() < 1e-9 * mp.transverse_inertia         # principal axes = x, y, z
    assert p.mesh.nodes[:, 2].max() == pytest.approx(0.0, abs=1e-12)  # nose tip at z = 0
    # overall length: the area-preserving radii leave it exact for bullets; the sphere's vertices
    # (its poles included) stand f − 1 ≤ 2.3 % proud (solver/projectiles/meshing.py)
    assert p.mesh.nodes[:, 2].min() == pytest.approx(-length, rel=TOL if p.info.kind == "bullet" else 0.025)
    assert set(p.region_materials) == set(p.mesh.region_names)
    assert all(m in MATERIALS for m in p.region_materials.values())


@pytest.mark.parametrize("pid", BULLETS)
def test_design_geometry_reproduces_the_documented_mass(pid):
    body = {"7n6": body_7n6, "vmax-5.45": body_vmax}[pid]()
    design = design_mass_properties(body, part_densities(body.part_materials))
    assert rel(design.mass, CATALOGUE[pid].mass) < 1e-3
    assert body.length == pytest.approx(CATALOGUE[pid].length, rel=1e-12)
    assert 2 * body.max_radius() == pytest.approx(CATALOGUE[pid].diameter, rel=1e-12)


def test_7n6_design_values_and_com_towards_the_tail():
    body = body_7n6()
    d = design_mass_properties(body, part_densities(body.part_materials))
    # the values written in the body_7n6 docstring
    assert d.com_z == pytest.approx(-15.38e-3, rel=2e-3)
    assert d.part_masses["jacket"] == pytest.approx(1.484e-3, rel=2e-3)
    assert d.part_masses["filler"] == pytest.approx(0.244e-3, rel=5e-3)
    assert d.part_masses["core"] == pytest.approx(1.692e-3, rel=2e-3)
    assert d.axial_inertia == pytest.approx(1.174e-8, rel=2e-3)
    assert d.transverse_inertia == pytest.approx(1.142e-7, rel=2e-3)
    middle = -body.length / 2
    assert d.com_z < middle - 2e-3                                    # > 2 mm behind the middle
    mesh_com = build_projectile("7n6", 3).mass_properties.center_of_mass[2]
    assert mesh_com < middle - 2e-3
    assert abs(mesh_com - d.com_z) < 0.02 * abs(d.com_z)
    # the cavity and lead filler are what push it back: filling the cavity with steel moves it forward
    solid = RevolvedBody("solid", tuple(ProfileSegment(s.z0, s.z1, tuple(
        ProfileLayer(l.outer_radius, l.part or "core") for l in s.layers)) for s in body.segments),
        body.part_materials)
    assert design_mass_properties(solid, part_densities(solid.part_materials)).com_z > d.com_z


def test_7n6_cavity_is_void_and_5_mm_long():
    body = body_7n6()
    cavity = [s for s in body.segments if s.layers[0].part is None]
    assert len(cavity) == 1 and cavity[0].z1 - cavity[0].z0 == pytest.approx(5e-3)
    p = build_projectile("7n6", 3)
    c = p.mesh.element_centroids()
    r = np.hypot(c[:, 0], c[:, 1])
    inside = (c[:, 2] < cavity[0].z1) & (c[:, 2] > cavity[0].z0) & (r < 0.5 * body.outer_radius(cavity[0].z1))
    assert not inside.any()


def test_7n6_copper_plating_variant():
    p = build_body(body_7n6(copper_plating=30e-6), 3, info=CATALOGUE["7n6"])
    assert p.region_materials["plating"] == "copper-ofhc"
    assert rel(p.mass_properties.mass, 3.42e-3) < TOL
    assert p.mass_properties.region_masses["plating"] > 0.0


@pytest.mark.parametrize("pid", tuple(CATALOGUE))
def test_symmetry_variants_give_the_same_full_body_properties(pid):
    full = build_projectile(pid, 3, "full")
    for symmetry, fraction in (("half", 2), ("quarter", 4)):
        cut = build_projectile(pid, 3, symmetry)
        cut.mesh.validate()
        assert cut.mesh.n_elements * fraction == full.mesh.n_elements
        assert "sym_y" in cut.mesh.node_sets
        assert cut.mesh.nodes[:, 1].min() >= 0.0
        if symmetry == "quarter":
            assert cut.mesh.nodes[:, 0].min() >= 0.0 and "sym_x" in cut.mesh.node_sets
        a, b = cut.mass_properties, full.mass_properties
        assert a.mass == pytest.approx(b.mass, rel=1e-12)
        np.testing.assert_allclose(a.center_of_mass, b.center_of_mass, atol=1e-12 * full.info.length)
        np.testing.assert_allclose(a.inertia, b.inertia, atol=1e-10 * b.transverse_inertia)
        for region, m in b.region_masses.items():
            assert a.region_masses[region] == pytest.approx(m, rel=1e-12)


# ------------------------------------------------------------------------------ spheres

@pytest.mark.parametrize("n", PRESETS + (6,))
def test_bb_sphere(n):
    p = build_projectile("bb-4.5", n)
    r = 2.25e-3
    m = 7850.0 * 4 / 3 * math.pi * r ** 3
    assert p.info.mass == pytest.approx(0.375e-3, rel=2e-3)
    mp = p.mass_properties
    assert rel(mp.mass, m) < 1e-9                       # volume-corrected cube-sphere
    assert abs(mp.center_of_mass[2] + r) < TOL * 2 * r  # within 2 % of the length (the pole stands proud by ≤ 2.3 % r)
    for i in range(3):
        assert rel(mp.inertia[i, i], 0.4 * m * r * r) < TOL


def test_sphere_of_any_diameter_and_material():
    p = build_projectile(SphereProjectile(diameter_mm=8.0, material="lead"), 3, "half")
    r = 4e-3
    m = 11340.0 * 4 / 3 * math.pi * r ** 3
    assert p.region_materials == {"sphere": "lead"}
    assert p.info.materials == ("lead",)
    assert rel(p.mass_properties.mass, m) < TOL
    assert rel(p.mass_properties.axial_inertia, 0.4 * m * r * r) < TOL


# ------------------------------------------------------------------------------ custom profiles

def custom_profile(**kw):
    regions = [
        ProfileRegion(z_start_mm=0.0, z_end_mm=6.0, radius_start_mm=0.8, radius_end_mm=2.8, material="polymer-tip"),
        ProfileRegion(z_start_mm=6.0, z_end_mm=18.0, radius_start_mm=2.8, radius_end_mm=2.8, material="lead"),
        ProfileRegion(z_start_mm=18.0, z_end_mm=21.0, radius_start_mm=2.8, radius_end_mm=2.3, material="gilding-metal"),
    ]
    return RevolvedProjectile(name="test-profile", regions=regions, **kw)


def frustum_mass(spec):
    return sum(MATERIALS[s.material].density * math.pi * (s.z_end_mm - s.z_start_mm) * 1e-3 / 3.0
               * ((s.radius_start_mm * 1e-3) ** 2 + s.radius_start_mm * s.radius_end_mm * 1e-6
                  + (s.radius_end_mm * 1e-3) ** 2) for s in spec.regions)


@pytest.mark.parametrize("symmetry", ["full", "quarter"])
def test_custom_revolved_profile_mass_matches_frustum_formula(symmetry):
    spec = custom_profile()
    p = build_projectile(spec, 3, symmetry)
    p.mesh.validate()
    assert rel(p.mass_properties.mass, frustum_mass(spec)) < TOL
    assert rel(p.info.mass, frustum_mass(spec)) < 1e-9
    assert p.region_materials == {m: m for m in ("polymer-tip", "lead", "gilding-metal")}
    z = p.mesh.nodes[:, 2]
    assert z.max() == pytest.approx(0.0, abs=1e-12) and z.min() == pytest.approx(-21e-3, rel=1e-12)
    # the nose (polymer) is at the front, the gilding-metal base at the back
    c = p.mesh.element_centroids()[:, 2]
    reg = np.array(p.mesh.region_names)[p.mesh.element_region]
    assert c[reg == "polymer-tip"].min() > c[reg == "lead"].max() - 1e-12
    assert c[reg == "gilding-metal"].max() < c[reg == "lead"].min() + 1e-12
    d = p.design
    assert rel(p.mass_properties.transverse_inertia, d.transverse_inertia) < TOL


def test_custom_profile_with_a_radius_step_is_refused_by_name():
    regions = [ProfileRegion(z_start_mm=0, z_end_mm=5, radius_start_mm=1, radius_end_mm=2, material="lead"),
               ProfileRegion(z_start_mm=5, z_end_mm=9, radius_start_mm=2.5, radius_end_mm=2.5, material="lead")]
    with pytest.raises(ValueError, match=r"regions\[1\]\.radius_start_mm"):
        revolved_body_from_scene(RevolvedProjectile(regions=regions))


# ------------------------------------------------------------------------------ mesh files

def test_mesh_file_round_trip(tmp_path):
    built = build_projectile("7n6", 2)
    mm = built.mesh.transformed(rotation=np.eye(3) * 1e3, translation=(0.0, 0.0, 40.0))  # file in mm, offset
    path = tmp_path / "bullet.vtu"
    write_hex_mesh(path, mm)
    spec = MeshFileProjectile(path=str(path), unit_m=1e-3, region_materials=dict(built.region_materials))
    for symmetry in ("full", "half", "quarter"):
        back = build_projectile(spec, 2, symmetry)
        assert back.region_materials == built.region_materials
        assert back.mass_properties.mass == pytest.approx(built.mass_properties.mass, rel=1e-9)
        np.testing.assert_allclose(back.mass_properties.center_of_mass, built.mass_properties.center_of_mass,
                                   atol=1e-9)
        np.testing.assert_allclose(back.mass_properties.inertia, built.mass_properties.inertia,
                                   rtol=1e-6, atol=1e-6 * built.mass_properties.transverse_inertia)
        assert back.mesh.nodes[:, 2].max() == pytest.approx(0.0, abs=1e-12)
    assert back.info.mass == pytest.approx(built.mass_properties.mass, rel=1e-9)
    assert back.info.length == pytest.approx(25e-3, rel=1e-6)


def test_mesh_file_unmapped_region_is_named(tmp_path):
    built = build_projectile("7n6", 2)
    path = tmp_path / "bullet.vtu"
    write_hex_mesh(path, built.mesh)
    spec = MeshFileProjectile(path=str(path), unit_m=1.0, region_materials={"jacket": "steel-1006",
                                                                            "core": "steel-1006"})
    with pytest.raises(ValueError, match="filler"):
        build_projectile(spec, 2)


def test_asymmetric_mesh_file_refuses_half_model(tmp_path):
    mesh = box(2, 2, 4, 4.0, 4.0, 10.0).transformed(translation=(-1.0, -2.0, -10.0))  # not symmetric in x
    mesh.region_names = ["slug"]
    path = tmp_path / "slug.vtu"
    write_hex_mesh(path, mesh)
    spec = MeshFileProjectile(path=str(path), region_materials={"slug": "lead"})
    assert build_projectile(spec, 2, "half").mass_properties.mass > 0           # symmetric in y: fine
    with pytest.raises(ValueError, match="not mirror-symmetric"):
        build_projectile(spec, 2, "quarter")


# ------------------------------------------------------------------------------ outlines

@pytest.mark.parametrize("pid", tuple(CATALOGUE))
def test_projectile_outline(pid):
    outline = projectile_outline(pid)
    info = CATALOGUE[pid]
    p = build_projectile(pid, 2)
    assert set(outline) == set(p.region_materials)
    pts = np.array([pt for polys in outline.values() for poly in polys for pt in poly])
    assert pts[:, 1].min() >= 0.0 and pts[:, 1].max() == pytest.approx(info.diameter / 2 * 1e3, rel=1e-3)
    assert pts[:, 0].max() == pytest.approx(0.0, abs=1e-9)
    assert pts[:, 0].min() == pytest.approx(-info.length * 1e3, rel=1e-6)
    # the polygons' area of revolution gives the body's volume (Pappus, trapezoids)
    volume = 0.0
    for polys in outline.values():
        for poly in polys:
            z, r = np.array(poly).T
            zn, rn = np.roll(z, -1), np.roll(r, -1)
            volume += abs(np.sum(np.pi * (r * r + r * rn + rn * rn) / 3.0 * (zn - z)))
    exact = sum(m / MATERIALS[p.region_materials[reg]].density for reg, m in p.design.part_masses.items()) * 1e9
    assert volume == pytest.approx(exact, rel=0.01)
    for path in outline_svg_paths(pid).values():
        assert path.startswith("M ") and path.endswith("Z")


def test_outline_does_not_import_numpy_or_numba():
    code = ("import sys; from solver.projectiles import projectile_outline; projectile_outline('7n6'); "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('numpy', 'numba', 'meshio')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
