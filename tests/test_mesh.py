"""The bird's mesh and rig: closed surfaces, feather counts, the core's geometry, smooth skinning
that does not tear, bones along the limbs, placement in the world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import geometry as G
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import Flight, fly
from birdflight.core.params import Scenario
from birdflight.export import mesh as M
from birdflight.export import rig as R
from birdflight.scenario import load

from .conftest import SCENARIOS, with_

DEG = math.pi / 180


@pytest.fixture(scope="module")
def flight(handcrafted: Scenario) -> Flight:
    return fly(with_(handcrafted, simulation={"duration": 1.0}))


@pytest.fixture(scope="module")
def pigeon() -> Scenario:
    return load(SCENARIOS / "pigeon.toml")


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


def _welded(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Faces with coincident vertices (texture seams) merged into one index."""
    _, first, inverse = np.unique(np.round(v, 9), axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)][f]


def _assert_closed(v: np.ndarray, fp: np.ndarray, name: str) -> None:
    edges = np.concatenate([fp[:, [0, 1]], fp[:, [1, 2]], fp[:, [2, 0]]])
    directed = {tuple(e) for e in edges}
    assert len(directed) == len(edges), f"{name}: a directed edge occurs twice"
    assert all((b, a) in directed for a, b in directed), f"{name}: open or misoriented edge"
    n_v = len(np.unique(fp))
    assert n_v - len(edges) // 2 + len(fp) == 2, f"{name}: not of sphere topology"
    area = np.linalg.norm(np.cross(v[fp[:, 1]] - v[fp[:, 0]], v[fp[:, 2]] - v[fp[:, 0]]), axis=1)
    assert area.min() > 1e-12, f"{name}: degenerate triangle"
    assert _integrals(v, fp)[0] > 0, f"{name}: wound inward"


@pytest.mark.parametrize("pose", range(4))
def test_solid_pieces_are_closed_outward_surfaces(
    handcrafted: Scenario, flight: Flight, pose: int
) -> None:
    """Body, head, neck, beak, the coverts of each wing, the tail coverts and each leg are closed
    2-manifolds of sphere topology wound outward (after welding texture seams), at any pose;
    every feather is a sheet of non-degenerate triangles."""
    m = M.model(handcrafted)
    v, f, _ = M.bird_mesh(handcrafted, _angle_sets(flight)[pose])
    solid = ("body", "head", "neck", "beak", "coverts.R", "coverts.L", "tail_coverts", "leg.R")
    for k, name in enumerate(m.pieces):
        fp = f[m.piece_ids == k]
        if name in solid or name.startswith("toe."):
            _assert_closed(v, _welded(v, fp), name)
        else:
            a = np.cross(v[fp[:, 1]] - v[fp[:, 0]], v[fp[:, 2]] - v[fp[:, 0]])
            assert np.linalg.norm(a, axis=1).min() > 1e-12, f"{name}: degenerate triangle"


def test_topology_does_not_depend_on_the_pose(handcrafted: Scenario, flight: Flight) -> None:
    meshes = [M.bird_mesh(handcrafted, a) for a in _angle_sets(flight)]
    for v, f, ids in meshes[1:]:
        assert v.shape == meshes[0][0].shape
        np.testing.assert_array_equal(f, meshes[0][1])
        np.testing.assert_array_equal(ids, meshes[0][2])
    assert set(np.unique(meshes[0][2])) == set(range(len(M.PARTS)))
    assert 3000 < len(meshes[0][1]) < 8000  # a few thousand triangles


def test_feathers_are_the_appearance_counts(handcrafted: Scenario, pigeon: Scenario) -> None:
    """Per wing the scenario's primaries (P1 .. P10), secondaries and, of the primaries, the
    outer ``fingers`` on bones of their own; the tail's rectrices in pairs on their bones."""
    for scn, counts in ((handcrafted, (10, 14, 7, 12)), (pigeon, (10, 12, 4, 12))):
        ap = scn.appearance
        assert (ap.primaries, ap.secondaries, ap.fingers, ap.rectrices) == counts
        pieces = M.model(scn).pieces
        for side in "RL":
            assert sorted(p for p in pieces if p.startswith(f"primary.{side}.")) == [
                f"primary.{side}.{k:02d}" for k in range(1, ap.primaries + 1)
            ]
            assert len([p for p in pieces if p.startswith(f"secondary.{side}.")]) == ap.secondaries
        assert len([p for p in pieces if p.startswith("rectrix.")]) == ap.rectrices
        names = R.skeleton(scn).names
        fingers = [n for n in names if n.startswith("wing.R.primary.")]
        assert fingers == [f"wing.R.primary.{p:02d}" for p in range(10, 10 - ap.fingers, -1)]
        assert len([n for n in names if n.startswith("tail.")]) == ap.rectrices


def test_left_wing_is_the_mirror_image_of_the_right(handcrafted: Scenario, flight: Flight) -> None:
    v, f, ids = M.bird_mesh(handcrafted, _angle_sets(flight)[3])
    right, left = f[ids == M.PART_WING_R], f[ids == M.PART_WING_L]
    offset = left.min() - right.min()
    np.testing.assert_array_equal(left, right[:, ::-1] + offset)  # same triangles, flipped winding
    np.testing.assert_allclose(v[np.unique(left)], v[np.unique(right)] * [1, 1, -1], atol=1e-12)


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


def _covert_rings(scn: Scenario, v: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The right coverts' rings at span distances ``r`` from the shoulder (rest pose), taken
    from ``v``, as (len(r), 2n, 3)."""
    m = M.model(scn)
    k = m.pieces.index("coverts.R")
    idx = np.unique(m.faces[m.piece_ids == k]).reshape(-1, 2 * M.AEROFOIL_POINTS)
    ring_r = m.vertices[idx[:, 0], 2] - scn.bird.shoulder_z
    pick = [int(np.argmin(np.abs(ring_r - x))) for x in r]
    np.testing.assert_allclose(ring_r[pick], r, atol=1e-12)
    return v[idx[pick]]


def test_coverts_sit_on_the_cores_stations(handcrafted: Scenario, flight: Flight) -> None:
    """The coverts' sections are the core's stations (geometry.wing_pose): at rest exactly (leading
    edge a quarter chord ahead of the station point, in the plane normal to the span); at a
    flight pose the skinned leading edges stay within 6 % of the chord of the core's (the rig
    blends the twist and the wrist's bend over a few centimetres)."""
    km = packing.pack(handcrafted)
    lay = R.layout(handcrafted)
    st = km.stations
    inside = (st[:, G.ST_SEG] == 0) | (st[:, G.ST_R] < lay.r_fingers)
    r = np.where(st[:, G.ST_SEG] == 0, st[:, G.ST_R], lay.span_s + st[:, G.ST_R])[inside]
    n = M.AEROFOIL_POINTS
    for pose, tol in ((0, 1e-12), (1, 0.06), (2, 0.06), (3, 0.06)):
        angles = _angle_sets(flight)[pose]
        v, _, _ = M.bird_mesh(handcrafted, angles)
        rings = _covert_rings(handcrafted, v, r)
        out = np.empty((km.stations.shape[0], K.N_POSE))
        G.wing_pose(np.r_[angles, np.zeros(6)], km.stations, km.shoulder, out)
        p, c, nrm, th, chord = out[:, 0:3], out[:, 12:15], out[:, 9:12], out[:, 15:16], out[:, 16]
        c_t = c * np.cos(th) + nrm * np.sin(th)
        le = (p + 0.25 * chord[:, None] * c_t)[inside]
        err = np.linalg.norm(rings[:, n - 1] - le, axis=1) / chord[inside]
        assert err.max() < tol, (pose, err.max())


def test_body_and_head_give_the_cores_mass_properties(handcrafted: Scenario) -> None:
    """The meshed body (four quarter-ellipsoids) and head, filled with the core's masses at
    uniform density, have the centre of mass and pitch inertia of
    geometry.body_mass_properties; the error is the polyhedral discretisation's, O(h^2)."""
    b = handcrafted.bird
    m_body, m_head = b.body_mass, b.head_mass
    ref = np.array(G.bird_body_mass_properties(b))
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
        assert volumes[M.PART_BODY] == pytest.approx(body_volume, rel=0.035 / detail**2)
        assert volumes[M.PART_HEAD] == pytest.approx(head_volume, rel=0.035 / detail**2)
        errors.append(np.abs([xc - ref[0], yc - ref[1], (inertia - ref[2]) / ref[2]]))
    assert np.all(errors[0] < [3e-4, 3e-4, 1.2e-2])  # detail 1 (16 rings of 24 points)
    assert np.all(errors[0] / errors[1] > 3.5)  # halving the mesh spacing: about 4x smaller


def test_skin_weights_blend_up_to_four_joints(handcrafted: Scenario) -> None:
    """At most four influences a vertex, non-negative, summing to 1; across the elbow, wrist and
    hand the weights blend (vertices with two influences); bird_mesh is linear blend skinning
    of the rest mesh with proper rigid joint transforms."""
    m = M.model(handcrafted)
    assert m.joints.shape == m.weights.shape == (len(m.vertices), 4)
    assert np.all(m.weights >= 0)
    np.testing.assert_allclose(m.weights.sum(1), 1.0, atol=1e-12)
    names = m.skeleton.names
    for joint in ("wing.R.elbow", "wing.R.wrist", "wing.R.hand", "chest", "neck"):
        j = names.index(joint)
        w = np.where(m.joints == j, m.weights, 0).sum(1)
        assert np.any((w > 0.2) & (w < 0.8)), f"no blended vertex at {joint}"
    angles = np.array([30, -20, 15, -25, 10, -15]) * DEG
    t = M.joint_transforms(handcrafted, angles)
    for k in range(len(t)):
        np.testing.assert_allclose(t[k, :3, :3] @ t[k, :3, :3].T, np.eye(3), atol=1e-12)
        assert np.linalg.det(t[k, :3, :3]) == pytest.approx(1.0)
    mats = t @ np.linalg.inv(m.rest)
    hom = np.c_[m.vertices, np.ones(len(m.vertices))]
    expected = sum(
        m.weights[:, k, None] * np.einsum("nab,nb->na", mats[m.joints[:, k]], hom)[:, :3]
        for k in range(4)
    )
    np.testing.assert_allclose(M.bird_mesh(handcrafted, angles)[0], expected, atol=1e-12)


CHAINS = [
    ("body", "chest"),
    ("chest", "neck"),
    ("neck", "head"),
    ("tail", "tail.R.01"),
    ("leg.R", "foot.R"),
    *(
        (f"wing.{s}.{a}", f"wing.{s}.{b}")
        for s in "RL"
        for a, b in (
            ("shoulder", "elbow"),
            ("elbow", "wrist"),
            ("wrist", "hand"),
            ("hand", "primary.10"),
        )
    ),
]


@pytest.mark.parametrize("scn_name", ["eagle_handcrafted", "pigeon"])
def test_bones_run_along_the_limbs(scn_name: str) -> None:
    """Each chain child sits on its parent's local +y axis (the bone direction) and is the
    parent's nearest child, in the rest pose and in every pose (joints only turn), so an importer
    that ends a bone at its nearest child (Blender's) ends it on the child's head.  The wing
    bones point out along the span, the spine forward, the tail back."""
    scn = load(SCENARIOS / f"{scn_name}.toml")
    skel = R.skeleton(scn)
    names = skel.names
    drives = [R.rest_drive(), R.flap_cycle_drive(scn, 12), R.glide_drive(scn, 1)]
    for drive in drives:
        local = R.local(skel.parents, R.pose(scn, drive))
        for parent, child in CHAINS:
            p, c = names.index(parent), names.index(child)
            t = local[:, c, :3, 3]
            assert np.all(t[:, 1] > 1e-3), (parent, child)
            np.testing.assert_allclose(t[:, [0, 2]], 0.0, atol=1e-12)
            others = [j for j, q in enumerate(skel.parents) if q == p and j != c]
            for o in others:
                assert np.all(np.linalg.norm(local[:, o, :3, 3], axis=1) >= t[:, 1] - 1e-9), (
                    parent,
                    names[o],
                )
        # Joints only turn: every local translation is the rest one.
        rest = R.local(skel.parents, R.rest_pose(scn)[None])
        np.testing.assert_allclose(
            local[:, :, :3, 3],
            np.broadcast_to(rest[:, :, :3, 3], local[:, :, :3, 3].shape),
            atol=1e-12,
        )
    rest = R.rest_pose(scn)
    y = {n: rest[names.index(n), :3, 1] for n in names}
    assert y["wing.R.shoulder"][2] > 0.99 and y["wing.L.shoulder"][2] < -0.99  # out along z
    assert y["body"][0] > 0.99 and y["tail"][0] < -0.9  # spine forward, tail back


def _edge_stretch(scn: Scenario, rest_v: np.ndarray, posed: np.ndarray) -> float:
    m = M.model(scn)
    f = m.faces
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    before = np.linalg.norm(rest_v[e[:, 0]] - rest_v[e[:, 1]], axis=1)
    after = np.linalg.norm(posed[e[:, 0]] - posed[e[:, 1]], axis=1)
    return float((after / before).max())


@pytest.mark.parametrize(
    ("axis", "bound", "rigid_above"),
    [(0, 1.25, 1.4), (2, 1.75, 2.4)],
    ids=["raise-forearm", "fold-forearm"],
)
def test_bending_the_elbow_by_hand_does_not_tear_the_wing(
    handcrafted: Scenario, axis: int, bound: float, rigid_above: float
) -> None:
    """An animator turns the right elbow by 30 deg from the rest pose, about the bone's x (the
    chord: the forearm rises) or z (the wing's normal: the forearm folds back in the wing's
    plane).  No edge of the skinned mesh stretches by more than ``bound`` (18 % and 67 %
    measured; folding a 0.5 m chord in its plane must stretch the trailing edge).  With every
    vertex following only its strongest joint (the old rigid skinning) the same bend stretches
    an edge beyond ``rigid_above`` (1.57 and 2.9 measured), so the bounds are not free."""
    m = M.model(handcrafted)
    skel = m.skeleton
    local = R.local(skel.parents, m.rest)
    e = skel.names.index("wing.R.elbow")
    i, k = [(1, 2), None, (0, 1)][axis]
    c, s = math.cos(30 * DEG), math.sin(30 * DEG)
    bend = np.eye(4)
    bend[i, i], bend[k, k], bend[i, k], bend[k, i] = c, c, -s, s
    local[e] = local[e] @ bend
    world = np.empty_like(local)
    for j, p in enumerate(skel.parents):
        world[j] = local[j] if p < 0 else world[p] @ local[j]
    posed = M.skin(m, world)
    assert np.linalg.norm(posed - m.vertices, axis=1).max() > 0.1  # the forearm did move
    stretch = _edge_stretch(handcrafted, m.vertices, posed)
    assert stretch < bound, stretch
    rigid = M.Model(
        **{
            **m.__dict__,
            "joints": m.joints[:, :1].repeat(4, 1),
            "weights": np.c_[np.ones(len(m.vertices)), np.zeros((len(m.vertices), 3))],
        }
    )
    assert _edge_stretch(handcrafted, m.vertices, M.skin(rigid, world)) > rigid_above


def test_drive_follows_the_flight(handcrafted: Scenario) -> None:
    """Over the shipped hand-crafted flight: fingers spread in the glide and closed on the
    upstroke; the tail fanned in the landing and at low speed, closer in faster flight; legs
    lowered only in the landing; the head turned against the body's pitch."""
    fl = fly(handcrafted)
    d = R.flight_drive(fl)
    t = fl.t
    glide = (t > 6.0) & (t < 7.3)
    bt = handcrafted.beat
    rate = bt.flap_amplitude_secondaries * 2 * math.pi * bt.frequency
    up = (fl.diag(K.D_FLAP) > 0.99) & (np.gradient(d.angles[:, 0], t) > 0.1 * rate)
    land = t > 12.0
    assert up.sum() > 20 and d.fingers[glide].min() > 0.95 and d.fingers[up].max() < 1e-9
    assert d.tail[land].min() > 0.99 and d.legs[land].min() > 0.99
    assert d.legs[t < 10.5].max() < 1e-9
    speed = fl.diag(K.D_AIRSPEED)
    fast = speed > handcrafted.appearance.tail_closed_speed
    landing = R.mode_weight(handcrafted, t, "land") > 0
    assert fast.any() and d.tail[fast & ~landing].max() < 1e-9
    np.testing.assert_allclose(
        d.head_pitch,
        np.clip(fl.climb_angle - fl.body_angle, -R.HEAD_PITCH_LIMIT, R.HEAD_PITCH_LIMIT),
    )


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
    drive = M.flight_drive(fl).at(7)
    v_body, f, ids = M.bird_mesh(scn, np.zeros(6), drive=drive)
    v, f2, ids2 = M.world_mesh(fl, 7)
    np.testing.assert_array_equal(f, f2)
    rot, t = M.body_to_world(fl, 7)
    cg = rot @ [fl.diag(K.D_XCG)[7], fl.diag(K.D_YCG)[7], 0] + t
    np.testing.assert_allclose(cg, [fl.x[7], fl.y[7], 0], atol=1e-12)
    np.testing.assert_allclose(v, v_body @ rot.T + t, atol=1e-12)
    body = np.unique(f[ids == M.PART_BODY])
    head, tail = (np.unique(f[ids == pid]) for pid in (M.PART_BODY, M.PART_TAIL))
    body_axis = v[body].max(0) - v[body].min(0)
    assert abs(body_axis[0]) > 0.3
    ahead = v[head].mean(0) - v[tail].mean(0)
    ahead_body = v_body[head].mean(0) - v_body[tail].mean(0)
    assert heading * ahead[0] > 0.2
    rise = math.atan2(ahead[1], heading * ahead[0]) - math.atan2(ahead_body[1], ahead_body[0])
    assert rise == pytest.approx(fl.body_angle[7], abs=1e-12)
    right = v[np.unique(f[ids == M.PART_WING_R])][:, 2]
    assert np.mean(heading * right > 0) > 0.97


def _lowest_by_part(v: np.ndarray, f: np.ndarray, ids: np.ndarray) -> dict[str, float]:
    """The lowest world Y of each part's vertices."""
    part = np.full(len(v), -1)
    part[f.reshape(-1)] = np.repeat(ids, 3)
    return {name: float(v[part == k, 1].min()) for k, name in enumerate(M.PARTS)}


@pytest.mark.parametrize("body_deg", [0.0, 20.0, 40.0, 70.0])
def test_the_cores_feet_are_the_drawn_toes(pigeon: Scenario, body_deg: float) -> None:
    """core.feet's toe tips are vertices of the drawn legs (lowered, swung for the body angle):
    the lowest drawn leg vertex of the pitched bird is the core's clearance below the body
    centre, to the micrometre."""
    from birdflight.core import feet

    th = body_deg * DEG
    one = np.ones(1)
    drive = R.Drive(np.zeros((1, 6)), one, one, one, np.zeros(1), np.full(1, th))
    v, f, ids = M.bird_mesh(pigeon, np.zeros(6), 1, drive=drive)
    part = np.full(len(v), -1)
    part[f.reshape(-1)] = np.repeat(ids, 3)
    legs = v[part == M.PART_LEGS]
    tips = feet.toe_tips(pigeon, th)
    assert np.linalg.norm(legs[:, None] - tips[None], axis=2).min(axis=0).max() < 1e-9
    up = np.array([math.sin(th), math.cos(th), 0.0])
    assert -(legs @ up).min() == pytest.approx(feet.clearance(pigeon, th), abs=1e-6)


@pytest.mark.parametrize("name", ["pigeon", "eagle_sweep"])
def test_the_drawn_bird_ends_standing_on_its_feet(name: str) -> None:
    """A flight that lands ends, as drawn (``rig.drawn``: its last row at the touchdown), with
    its lowered toes on the ground and every other part above them: the body, the raised
    tail and the wings clear the ground (measured at the pigeon's 37 deg and the sweep eagle's
    39 deg body angle: body 2 and 14 mm, tail 7 and 23 mm above)."""
    from birdflight.core import feet
    from birdflight.core.landing import touchdown_of

    f = fly(load(SCENARIOS / f"{name}.toml"))
    td = touchdown_of(f.scenario, f.rec, f.end)
    assert f.end == "landed" and td is not None
    d = R.drawn(f)
    assert d.t[-1] == pytest.approx(td.time) and d.t[-2] == f.t[-2] and len(d.t) == len(f.t)
    assert R.flight_drive(d).legs[-1] == pytest.approx(1.0)
    ground = f.scenario.simulation.ground
    # to 10 um: the row is blended linearly, the feet's height is not linear in the body angle
    assert feet.feet_heights(f.scenario, d.rec)[-1] == pytest.approx(ground, abs=1e-5)
    low = _lowest_by_part(*M.world_mesh(d, len(d.t) - 1))
    assert low["legs"] == pytest.approx(ground, abs=1e-5)
    assert all(y > ground for part, y in low.items() if part != "legs"), low
    # one step later, as recorded, the feet were already below it
    assert _lowest_by_part(*M.world_mesh(f, len(f.t) - 1))["legs"] < ground
