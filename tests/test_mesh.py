"""The bird's mesh: closed surfaces, the core's geometry, exact skinning, placement in the world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import geometry as G
from birdflight.core import kernel as K
from birdflight.core.flight import Flight, fly
from birdflight.core.params import Scenario
from birdflight.export import mesh as M

from .conftest import with_

DEG = math.pi / 180


@pytest.fixture(scope="module")
def flight(handcrafted: Scenario) -> Flight:
    return fly(with_(handcrafted, simulation={"duration": 1.0}))


def _angle_sets(flight: Flight) -> list[np.ndarray]:
    """Rest, mid-downstroke, mid-upstroke and an arbitrary pose with every angle non-zero."""
    ang = M.flight_angles(flight)
    return [np.zeros(6), ang[10], ang[19], np.array([30, -20, 15, -25, 10, -15]) * DEG]


def _integrals(v: np.ndarray, f: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume, first moments (3,) and second moments (integral of x^2, y^2, z^2) of a closed
    outward-wound triangle surface, summed over the tetrahedra it spans with the origin."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6
    first = (vol[:, None] * (a + b + c) / 4).sum(0)
    second = (vol[:, None] / 10 * (a * a + b * b + c * c + a * b + a * c + b * c)).sum(0)
    return float(vol.sum()), first, second


@pytest.mark.parametrize("pose", range(4))
def test_every_part_is_a_closed_outward_surface(
    handcrafted: Scenario, flight: Flight, pose: int
) -> None:
    """Each part is a closed 2-manifold of sphere topology, wound outward: every directed edge
    occurs once and its reverse once (no holes, no flipped triangle), V - E + F = 2, positive
    enclosed volume, no degenerate triangle."""
    v, f, ids = M.bird_mesh(handcrafted, _angle_sets(flight)[pose])
    assert set(np.unique(ids)) == set(range(len(M.PARTS)))
    for pid, name in enumerate(M.PARTS):
        fp = f[ids == pid]
        edges = np.concatenate([fp[:, [0, 1]], fp[:, [1, 2]], fp[:, [2, 0]]])
        directed = {tuple(e) for e in edges}
        assert len(directed) == len(edges), f"{name}: a directed edge occurs twice"
        assert all((b, a) in directed for a, b in directed), f"{name}: open or misoriented edge"
        n_v = len(np.unique(fp))
        assert n_v - len(edges) // 2 + len(fp) == 2, f"{name}: not of sphere topology"
        area = np.linalg.norm(
            np.cross(v[fp[:, 1]] - v[fp[:, 0]], v[fp[:, 2]] - v[fp[:, 0]]), axis=1
        )
        assert area.min() > 1e-10, f"{name}: degenerate triangle"
        assert _integrals(v, fp)[0] > 0, f"{name}: wound inward"


def test_topology_does_not_depend_on_the_pose(handcrafted: Scenario, flight: Flight) -> None:
    meshes = [M.bird_mesh(handcrafted, a) for a in _angle_sets(flight)]
    for v, f, ids in meshes[1:]:
        assert v.shape == meshes[0][0].shape
        np.testing.assert_array_equal(f, meshes[0][1])
        np.testing.assert_array_equal(ids, meshes[0][2])
    assert len(meshes[0][0]) == sum(M.part_vertex_counts(handcrafted))


def test_left_wing_is_the_mirror_image_of_the_right(handcrafted: Scenario, flight: Flight) -> None:
    v, f, ids = M.bird_mesh(handcrafted, _angle_sets(flight)[3])
    right, left = f[ids == M.PART_WING_R], f[ids == M.PART_WING_L]
    offset = left.min() - right.min()
    np.testing.assert_array_equal(left, right[:, ::-1] + offset)  # same triangles, flipped winding
    vr = v[np.unique(right)]
    vl = v[np.unique(left)]
    np.testing.assert_allclose(vl, vr * [1, 1, -1], atol=0)
    # Each wing's span line is on its own side.  (Not every vertex: a section is normal to its
    # swept span line, so with sweep the root section's trailing edge reaches across z = 0.)
    pose = M.wing_pose(handcrafted, _angle_sets(flight)[3])
    assert pose.origin[:, 2].min() >= handcrafted.bird.shoulder_z


def test_aerofoil_is_the_naca_section() -> None:
    """Closed trailing edge at (1, 0), leading edge at (0, 0), upper/lower pairs straddling the
    NACA mean line, maximum camber at 40 % chord and maximum thickness as asked."""
    camber, thickness, n = 0.05, 0.12, 401
    loop = M.aerofoil(camber, thickness, n)
    assert loop.shape == (2 * n - 2, 2)
    np.testing.assert_allclose(loop[0], [1, 0], atol=1e-15)
    np.testing.assert_allclose(loop[n - 1], [0, 0], atol=1e-15)
    upper = loop[1 : n - 1]
    lower = loop[2 * n - 3 : n - 1 : -1]
    mid = 0.5 * (upper + lower)
    x = mid[:, 0]
    yc = np.where(x < 0.4, camber / 0.16 * (0.8 * x - x**2), camber / 0.36 * (0.2 + 0.8 * x - x**2))
    np.testing.assert_allclose(mid[:, 1], yc, atol=1e-15)
    assert abs(x[np.argmax(mid[:, 1])] - 0.4) < 0.01
    assert mid[:, 1].max() == pytest.approx(camber, rel=1e-4)
    assert np.all(upper[:, 1] > lower[:, 1])
    assert np.linalg.norm(upper - lower, axis=1).max() == pytest.approx(thickness, rel=1e-3)


def test_wing_sections_sit_at_the_cores_station_poses(
    handcrafted: Scenario, flight: Flight
) -> None:
    """Each station's aerofoil lies in the plane normal to the core's span direction through the
    core's quarter-chord point, with its leading edge a quarter chord ahead along the twisted
    chord direction, its trailing edge three quarters behind, and the camber on the side of the
    twisted normal (kernel.pack / geometry.wing_pose, computed here without the mesh module)."""
    km = K.pack(handcrafted)
    n = M.AEROFOIL_POINTS
    per_ring = 2 * n - 2
    start = sum(M.part_vertex_counts(handcrafted)[: M.PART_WING_R])
    n_st = km.stations.shape[0]
    for angles in _angle_sets(flight):
        v, _, _ = M.bird_mesh(handcrafted, angles)
        rings = v[start : start + n_st * per_ring].reshape(n_st, per_ring, 3)
        out = np.empty((n_st, K.N_POSE))
        G.wing_pose(np.r_[angles, np.zeros(6)], km.stations, km.shoulder, out)
        p, e, nrm, c, th, chord = (
            out[:, 0:3],
            out[:, 6:9],
            out[:, 9:12],
            out[:, 12:15],
            out[:, 15:16],
            out[:, 16:17],
        )
        c_t = c * np.cos(th) + nrm * np.sin(th)
        n_t = nrm * np.cos(th) - c * np.sin(th)
        np.testing.assert_allclose(rings[:, n - 1], p + 0.25 * chord * c_t, atol=1e-12)  # LE
        np.testing.assert_allclose(rings[:, 0], p - 0.75 * chord * c_t, atol=1e-12)  # TE
        np.testing.assert_allclose(np.einsum("jka,ja->jk", rings - p[:, None], e), 0, atol=1e-12)
        up = np.einsum("jka,ja->jk", rings - p[:, None], n_t) / chord
        assert up.max(axis=1) == pytest.approx(np.full(n_st, up.max()), abs=1e-12)  # same shape
        assert up.max() > handcrafted.wing.camber  # upper surface above the camber's peak
        np.testing.assert_allclose(chord[:, 0], km.stations[:, G.ST_CHORD])


def test_body_and_head_give_the_cores_mass_properties(handcrafted: Scenario) -> None:
    """The meshed body (four quarter-ellipsoids) and head, filled with the core's masses at
    uniform density, have the centre of mass and pitch inertia of
    geometry.body_mass_properties; the error is the polyhedral discretisation's, O(h^2)."""
    b = handcrafted.bird
    m_body, m_head = b.body_mass, b.head_mass
    ref = np.array(G.bird_body_mass_properties(b))
    np.testing.assert_allclose(
        ref[:2], K.pack(handcrafted).p[[K.P_XBH, K.P_YBH]]
    )  # what the kernel uses
    errors = []
    for detail in (1, 2):
        v, f, ids = M.bird_mesh(handcrafted, np.zeros(6), detail)
        mass, first, second = 0.0, np.zeros(3), np.zeros(3)
        volumes = {}
        for pid, m in ((M.PART_BODY, m_body), (M.PART_HEAD, m_head)):
            vol, fm, sm = _integrals(v, f[ids == pid])
            volumes[pid] = vol
            mass, first, second = mass + m, first + m / vol * fm, second + m / vol * sm
        xc, yc = first[:2] / mass
        inertia = second[0] + second[1] - mass * (xc**2 + yc**2)
        bd, hd = b.body, b.head
        body_volume = math.pi * bd.half_width / 3 * (bd.front + bd.rear) * (bd.top + bd.bottom)
        head_volume = 4 / 3 * math.pi * hd.length * hd.height * hd.width
        assert volumes[M.PART_BODY] == pytest.approx(body_volume, rel=0.015 / detail**2)
        assert volumes[M.PART_HEAD] == pytest.approx(head_volume, rel=0.015 / detail**2)
        errors.append(np.abs([xc - ref[0], yc - ref[1], (inertia - ref[2]) / ref[2]]))
    assert np.all(errors[0] < [1e-4, 1e-4, 5e-3])  # detail 1: 0.04 mm, 0.03 mm, 0.25 %
    assert np.all(errors[0] / errors[1] > 3.5)  # halving the mesh spacing: about 4x smaller


def test_cg_of_the_meshed_bird_is_the_cores(handcrafted: Scenario, flight: Flight) -> None:
    """Body+head from the mesh and each station's mass at the mid-chord of its meshed section
    give the cg the flight recorded (D_XCG, D_YCG).  The core takes the mid-chord point without
    the twist (kernel.wing), which at the Table 1 twists moves the cg by up to 2.5 mm."""
    km = K.pack(handcrafted)
    n = M.AEROFOIL_POINTS
    per_ring = 2 * n - 2
    start = sum(M.part_vertex_counts(handcrafted)[: M.PART_WING_R])
    n_st = km.stations.shape[0]
    m_st = 2 * km.stations[:, G.ST_MASS]
    m_bh = km.p[K.P_MBH]
    ang = M.flight_angles(flight)
    for i in range(0, len(ang), 3):
        v, _, _ = M.bird_mesh(handcrafted, ang[i])
        rings = v[start : start + n_st * per_ring].reshape(n_st, per_ring, 3)
        mid_chord = 0.5 * (rings[:, 0] + rings[:, n - 1])
        cg = (m_bh * km.p[[K.P_XBH, K.P_YBH]] + m_st @ mid_chord[:, :2]) / handcrafted.bird.mass
        assert cg == pytest.approx([flight.diag(K.D_XCG)[i], flight.diag(K.D_YCG)[i]], abs=3e-3)


def test_skeleton_reproduces_the_mesh(handcrafted: Scenario, flight: Flight) -> None:
    """Moving each rest-pose vertex rigidly with its joint (joint transform at the pose times
    the inverse of the rest one) gives bird_mesh at that pose: the skinning is exact."""
    skel = M.skeleton(handcrafted)
    assert len(skel.names) == len(set(skel.names)) == 1 + 2 * (2 + 5 + 9)
    assert all(p < j for j, p in enumerate(skel.parents))  # parents first
    for name in (
        "root",
        "wing.L.shoulder",
        "wing.R.secondary.00",
        "wing.L.secondary.03",
        "wing.R.wrist",
        "wing.R.primary.07",
        "wing.L.primary.09",
    ):
        assert name in skel.names
    rest_v, _, _ = M.bird_mesh(handcrafted, np.zeros(6))
    joint = M.vertex_joints(handcrafted)
    assert joint.shape == (len(rest_v),)
    n_rigid = sum(M.part_vertex_counts(handcrafted)[: M.PART_WING_R])  # body ... tail
    assert np.all(joint[:n_rigid] == 0) and np.all(joint[n_rigid:] > 0)
    rest_t = M.joint_transforms(handcrafted, np.zeros(6))
    for angles in _angle_sets(flight):
        t = M.joint_transforms(handcrafted, angles)
        for k in range(len(t)):
            np.testing.assert_allclose(t[k, :3, :3] @ t[k, :3, :3].T, np.eye(3), atol=1e-12)
            assert np.linalg.det(t[k, :3, :3]) == pytest.approx(1.0)  # proper rotations only
        skin = np.einsum(
            "nab,nb->na", (t @ np.linalg.inv(rest_t))[joint], np.c_[rest_v, np.ones(len(rest_v))]
        )[:, :3]
        np.testing.assert_allclose(skin, M.bird_mesh(handcrafted, angles)[0], atol=1e-12)


def test_station_joints_only_twist_about_the_span(handcrafted: Scenario, flight: Flight) -> None:
    """Relative to its segment joint a station joint sits at a fixed place on the span axis and
    turns only about it, by the core's linear twist: what a rigger expects to see."""
    skel = M.skeleton(handcrafted)
    km = K.pack(handcrafted)
    st = km.stations
    n_s = handcrafted.wing.sections_secondaries
    angles = _angle_sets(flight)[3]
    t = M.joint_transforms(handcrafted, angles)
    ts, tp = angles[4], angles[5]
    for j in range(st.shape[0]):
        seg = "secondary" if j < n_s else "primary"
        idx = skel.names.index(f"wing.R.{seg}.{j if j < n_s else j - n_s + 1:02d}")
        local = np.linalg.inv(t[skel.parents[idx]]) @ t[idx]
        np.testing.assert_allclose(local[:3, 3], [0, 0, st[j, G.ST_R]], atol=1e-12)
        theta = st[j, G.ST_FRAC] * ts if j < n_s else ts + st[j, G.ST_FRAC] * tp
        c, s = math.cos(theta), math.sin(theta)
        np.testing.assert_allclose(local[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)


@pytest.mark.parametrize("heading", [1, -1])
def test_world_mesh_places_the_bird_on_its_path(handcrafted: Scenario, heading: int) -> None:
    """The recorded cg lands on the flight's (x, y); the body is rigidly moved; the head is
    ahead along the heading, tilted up by the body angle; the right wing is on the +z side
    when flying toward +X and on the -z side when flying toward -X."""
    scn = with_(
        handcrafted,
        simulation={"duration": 0.5},
        initial={"heading": heading, "position": (100.0, 20.0)},
    )
    fl = fly(scn)
    v_body, f, ids = M.bird_mesh(scn, M.flight_angles(fl)[7])
    v, f2, ids2 = M.world_mesh(fl, 7)
    np.testing.assert_array_equal(f, f2)
    rot, t = M.body_to_world(fl, 7)
    cg = rot @ [fl.diag(K.D_XCG)[7], fl.diag(K.D_YCG)[7], 0] + t
    np.testing.assert_allclose(cg, [fl.x[7], fl.y[7], 0], atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(v - v[0], axis=1), np.linalg.norm(v_body - v_body[0], axis=1), atol=1e-12
    )
    head, tail = (np.unique(f[ids == pid]) for pid in (M.PART_HEAD, M.PART_TAIL))
    ahead = v[head].mean(0) - v[tail].mean(0)
    ahead_body = v_body[head].mean(0) - v_body[tail].mean(0)
    assert heading * ahead[0] > 0.4
    rise = math.atan2(ahead[1], heading * ahead[0]) - math.atan2(ahead_body[1], ahead_body[0])
    assert rise == pytest.approx(fl.body_angle[7], abs=1e-12)
    right = v[np.unique(f[ids == M.PART_WING_R])][:, 2]
    assert np.all(heading * right > 0)
