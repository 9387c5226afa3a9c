"""``cuik singular --workspace`` (issue 22, item 2: the boundary of a planar arm's workspace)
against closed forms.

- A 2R arm with links ``l1, l2`` and no limits: its workspace is the annulus
  ``|l1 - l2| <= |p| <= l1 + l2``; the critical configurations are ``θ2 = 0, π``, their
  images the two circles. Every image box meets one of them; points sampled on both lie
  in some image box; the closed-form critical configurations lie in the configuration
  boxes, each set certified.
- A 3R arm with links ``l1, l2, l3``: the reachable set of an n-link arm is an annulus of
  outer radius ``Σ l_i`` and inner radius ``max(0, l_max - Σ_{others} l_i)``
  (J. O'Rourke, *Computational Geometry in C*, 2nd ed., Cambridge University Press 1998,
  §8.6, Theorem 8.6.3; for three links the inner radius is also written
  ``max(|l1 - l2| - l3, |l2 - l3| - l1, |l1 - l3| - l2, 0)``). The critical
  configurations are the collinear ones (``θ2, θ3 ∈ {0, π}``), mapped to circles of radii
  ``|l1 ± l2 ± l3|``: every image box meets one of them, and both boundary circles are
  covered.
- The boundary itself, by membership: on a grid, wherever a point is in the workspace
  (the closed form: the annulus, or for a 2R arm with limits its inverse kinematics) and
  a neighbour is not, the segment between them crosses the boundary, and some image box
  meets it.
- The command: JSON for the shipped 2R and 3R models, bad input in one line with exit 2.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mechanisms.workspace import classify_boundary, load_arm, serial_arm, workspace
from tests.helpers.paths import MODELS


def _circle_meets(lo, hi, r) -> bool:
    """Does the circle of radius ``r`` about the origin meet the box ``[lo, hi]`` (2-d)?"""
    near = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    far = np.maximum(np.abs(lo), np.abs(hi))
    return bool(np.hypot(*near) <= r <= np.hypot(*far))


def _image_arrays(ws):
    return np.array([b.image_lo for b in ws.images]), np.array([b.image_hi for b in ws.images])


def _covered(points, ws) -> np.ndarray:
    """For each point ``(B, 2)``: does some image box hold it?"""
    lo, hi = _image_arrays(ws)
    inside = (lo[None] <= points[:, None]) & (points[:, None] <= hi[None])
    return np.any(np.all(inside, axis=2), axis=1)


def _in_configuration_box(q, s) -> bool:
    """``q`` in the set's box, the angles modulo 2π."""
    q = s.lo + np.mod(np.asarray(q) - s.lo + 1e-12, 2 * math.pi) - 1e-12
    return bool(np.all(s.lo - 1e-12 <= q) and np.all(q <= s.hi + 1e-12))


def _crossings_met(ws, member, n=90) -> int:
    """On an ``n × n`` grid over the workspace's box, every pair of neighbours of which one is
    in the workspace (``member``, a closed form) and one is not: the segment between them
    crosses the boundary, so some image box must meet it. Returns the pairs checked."""
    lo, hi = _image_arrays(ws)
    r = 1.05 * max(np.max(np.abs(lo)), np.max(np.abs(hi)))
    xs = np.linspace(-r, r, n)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    inside = member(X, Y)
    checked = 0
    for axis in (0, 1):
        a = inside[:-1, :] if axis == 0 else inside[:, :-1]
        b = inside[1:, :] if axis == 0 else inside[:, 1:]
        for i, j in zip(*np.nonzero(a != b)):
            p = np.array([X[i, j], Y[i, j]])
            q = p + (np.array([xs[1] - xs[0], 0.0]) if axis == 0 else np.array([0.0, xs[1] - xs[0]]))
            seg_lo, seg_hi = np.minimum(p, q), np.maximum(p, q)
            meets = np.all((lo <= seg_hi) & (seg_lo <= hi), axis=1)
            assert meets.any(), f"the boundary between {p} and {q} is in no image box"
            checked += 1
    return checked


# -- 2R ----------------------------------------------------------------------------

@pytest.mark.parametrize("l1, l2", [(1.0, 0.6), (0.5, 1.25), (1.0, 1.0), (2.0, 0.3)])
def test_2r_boundary_is_the_two_circles(l1, l2):
    ws = workspace(serial_arm([l1, l2]), resolution=40)
    assert ws.complete
    assert [s.kind for s in ws.sets] == ["singular", "singular"] and all(s.certified for s in ws.sets)
    # the closed-form critical configurations (θ2 = 0, π, any θ1) in the configuration boxes
    for t1 in np.linspace(-math.pi, math.pi, 97):
        for t2 in (0.0, math.pi):
            assert any(_in_configuration_box([t1, t2], s) for s in ws.sets)
    radii = (l1 + l2, abs(l1 - l2))
    # every image box meets one of the circles (|l1 - l2| = 0: the point, r = 0)
    for b in ws.images:
        assert any(_circle_meets(b.image_lo, b.image_hi, r) for r in radii)
    # points of both circles in some image box
    t = np.linspace(0, 2 * math.pi, 721)
    for r in radii:
        assert _covered(np.stack([r * np.cos(t), r * np.sin(t)], axis=1), ws).all()
    # the images are thin: at most the asked width (1/40 of the workspace's box)
    assert max(float(np.max(b.image_hi - b.image_lo)) for b in ws.images) <= ws.width
    assert ws.width <= 2.05 * (l1 + l2) / 40
    annulus = lambda x, y: (np.hypot(x, y) <= l1 + l2) & (np.hypot(x, y) >= abs(l1 - l2))
    assert _crossings_met(ws, annulus) > 100


def test_image_boxes_hold_the_images_of_their_configurations():
    arm = serial_arm([1.0, 0.7, 0.4])
    ws = workspace(arm, resolution=24)
    rng = np.random.default_rng(1)
    for b in ws.images[::7]:
        q = b.lo + (b.hi - b.lo) * rng.random((20, 3))
        p = arm.position(q)
        assert np.all((b.image_lo <= p) & (p <= b.image_hi))


def test_2r_with_limits_every_face(tmp_path):
    """planar-2r-limits.urdf: the straight arm, the elbow at each limit, the shoulder at each
    limit; the boundary found by the closed-form inverse kinematics within the limits."""
    arm = load_arm(MODELS / "robots" / "planar-2r-limits.urdf")
    l1, l2 = 1.0, 0.6
    (s_lo, e_lo), (s_hi, e_hi) = arm.ranges()[0], arm.ranges()[1]
    ws = workspace(arm, resolution=60)
    assert ws.complete
    kinds = sorted((s.kind, tuple(sorted(s.face.items()))) for s in ws.sets)
    assert kinds == [("edge", (("elbow", "lower"),)), ("edge", (("elbow", "upper"),)),
                     ("edge", (("shoulder", "lower"),)), ("edge", (("shoulder", "upper"),)),
                     ("singular", ())]
    (interior,) = [s for s in ws.sets if s.kind == "singular"]
    assert interior.certified and abs(interior.point[1]) < 1e-12   # elbow = 0 (π is beyond the limits)
    assert (s_lo, s_hi, e_lo, e_hi) == (-0.5, 2.0, -2.0, 1.5)

    def member(x, y):
        r2 = x * x + y * y
        c = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        ok = np.abs(c) <= 1
        out = np.zeros(x.shape, dtype=bool)
        for sign in (1, -1):
            t2 = sign * np.arccos(np.clip(c, -1, 1))
            t1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
            t1 = s_lo + np.mod(t1 - s_lo, 2 * math.pi)
            out |= ok & (t1 <= s_hi) & (e_lo <= t2) & (t2 <= e_hi)
        return out

    assert _crossings_met(ws, member, n=120) > 200


# -- 3R ----------------------------------------------------------------------------

def inner_radius(lengths) -> float:
    """O'Rourke's Theorem 8.6.3: ``max(0, l_max - Σ others)``."""
    return max(0.0, 2 * max(lengths) - sum(lengths))


@pytest.mark.parametrize("lengths", [(1.0, 0.8, 0.5), (2.0, 0.5, 0.4), (0.5, 2.0, 0.4), (0.3, 0.4, 1.5)])
def test_3r_boundary_is_in_the_collinear_circles(lengths):
    l1, l2, l3 = lengths
    assert inner_radius(lengths) == pytest.approx(max(abs(l1 - l2) - l3, abs(l2 - l3) - l1, abs(l1 - l3) - l2, 0))
    ws = workspace(serial_arm(lengths), resolution=40)
    assert ws.complete and len(ws.sets) == 4 and all(s.certified for s in ws.sets)
    # the sets are the collinear configurations θ2, θ3 ∈ {0, π}, each in one box
    for t2 in (0.0, math.pi):
        for t3 in (0.0, math.pi):
            for t1 in np.linspace(-math.pi, math.pi, 31):
                assert sum(_in_configuration_box([t1, t2, t3], s) for s in ws.sets) == 1
    radii = [abs(l1 + a * l2 + b * l3) for a in (1, -1) for b in (1, -1)]
    for b in ws.images:
        assert any(_circle_meets(b.image_lo, b.image_hi, r) for r in radii)
    t = np.linspace(0, 2 * math.pi, 721)
    r_out, r_in = sum(lengths), inner_radius(lengths)
    for r in (r_out, r_in) if r_in > 0 else (r_out,):   # r_in = 0: a disc, no inner boundary
        assert _covered(np.stack([r * np.cos(t), r * np.sin(t)], axis=1), ws).all()
    annulus = lambda x, y: (np.hypot(x, y) <= r_out) & (np.hypot(x, y) >= r_in)
    assert _crossings_met(ws, annulus) > 100


def test_4r_arm_lambda_system():
    """Four free joints: Ĵᵀλ = 0 in (θ2, θ3, θ4, λ), square; 8 collinear sets, all certified."""
    lengths = (1.0, 0.7, 0.5, 0.3)
    ws = workspace(serial_arm(lengths), resolution=20)
    assert ws.complete and len(ws.sets) == 8 and all(s.certified for s in ws.sets)
    pts = np.array([s.point[1:] for s in ws.sets])
    assert np.allclose(np.minimum(np.abs(pts), np.abs(np.abs(pts) - math.pi)), 0, atol=1e-9)


# -- the command -------------------------------------------------------------------

def test_cli_workspace_json_and_plot(capsys, tmp_path):
    from cuik.__main__ import main

    png = tmp_path / "ws.png"
    assert main(["singular", str(MODELS / "robots/planar-2r.urdf"), "--workspace", "--json",
                 "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["kind"] == "workspace" and doc["complete"] and doc["joints"] == ["shoulder", "elbow"]
    assert doc["point"] == {"link": "tool", "offset": [0.0, 0.0]}
    assert len(doc["sets"]) == 2 and all(s["certified"] for s in doc["sets"])
    for b in doc["images"]:
        lo, hi = np.array(b["image"]).T
        assert _circle_meets(lo, hi, 1.6) or _circle_meets(lo, hi, 0.4)
    assert png.stat().st_size > 10_000
    # the shipped 3R (links 1.0, 0.8, 0.5), through its IK model, the point 0.2 beyond the tool
    assert main(["singular", str(MODELS / "robots/planar-3r-ik.toml"), "--workspace", "tool:0.2,0", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["joints"] == ["shoulder", "elbow", "wrist"] and len(doc["sets"]) == 4
    radii = [abs(1.0 + a * 0.8 + b * 0.7) for a in (1, -1) for b in (1, -1)]
    for b in doc["images"]:
        lo, hi = np.array(b["image"]).T
        assert any(_circle_meets(lo, hi, r) for r in radii)
    # text: one line per set
    assert main(["singular", str(MODELS / "robots/planar3r.urdf"), "--workspace", "link2"]) == 0
    out = capsys.readouterr().out
    assert "edge" in out and "joints shoulder;" in out


def test_cut_short_keeps_the_unfinished_boxes(capsys):
    """A solve stopped by --max-boxes: exit 3, not complete, and the unfinished boxes are kept,
    so the images still hold the boundary circles of the 3R arm (radius 2.3; the disc has no
    inner boundary)."""
    from cuik.__main__ import main

    assert main(["singular", str(MODELS / "robots/planar3r.urdf"), "--workspace", "--json", "--max-boxes", "2"]) == 3
    doc = json.loads(capsys.readouterr().out)
    assert not doc["complete"] and any(s["kind"] == "unfinished" for s in doc["sets"])
    lo = np.array([np.array(b["image"])[:, 0] for b in doc["images"]])
    hi = np.array([np.array(b["image"])[:, 1] for b in doc["images"]])
    t = np.linspace(0, 2 * math.pi, 361)
    pts = np.stack([2.3 * np.cos(t), 2.3 * np.sin(t)], axis=1)
    assert np.all(np.any(np.all((lo[None] <= pts[:, None]) & (pts[:, None] <= hi[None]), axis=2), axis=1))


@pytest.mark.parametrize("args, words", [
    (["robots/puma560-ik.toml", "--workspace"], ["puma560-ik.toml", "urdf", "not planar"]),
    (["robots/planar3r.urdf", "--workspace", "hand"], ["planar3r.urdf", "--workspace", "no link 'hand'"]),
    (["robots/planar3r.urdf", "--workspace", "tool:1"], ["--workspace", "LINK:X,Y"]),
    (["linkages/four-bar.toml", "--workspace"], ["four-bar.toml", "kind"]),
    (["robots/planar3r.urdf", "--workspace", "--legs", "1,2"], ["--legs"]),
])
def test_cli_workspace_bad_input(capsys, args, words):
    from cuik.__main__ import main

    assert main(["singular", str(MODELS / args[0]), *args[1:]]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    for w in words:
        assert w in err


# -- which critical images bound the workspace (--classify) --------------------------
#
# The truth is the closed form of each workspace (the annulus, or the inverse kinematics
# within the limits), never the code under test. Every arm has sets that must come out
# interior and sets that must come out boundary, so neither "all boundary" nor "all
# interior" passes.

def _set_radius(ws, k) -> float:
    """The distance from the root of set ``k``'s samples (one value for a circle)."""
    r = [float(np.hypot(*b.sample)) for b in ws.images if b.set == k]
    assert np.ptp(r) < 1e-9
    return r[0]


def _labels_by_radius(ws) -> dict[float, str]:
    return {round(_set_radius(ws, k), 9): ws.set_label(k) for k in range(len(ws.sets))}


def _check_certificates(ws, member):
    """Each label against the closed-form membership ``member(x, y)``: a boundary piece's
    proved-unreachable probe is outside W, its sample inside; an interior piece's probes
    and sample are all inside, and each reached configuration maps onto its probe."""
    arm = ws.arm
    for b in ws.images:
        pts = np.array([pr.point for pr in b.probes])
        assert member(*b.sample) and np.all(np.hypot(*(pts - b.sample).T) <= ws.delta * (1 + 1e-12))
        verdicts = [pr.verdict for pr in b.probes]
        if b.label == "boundary":
            out = [pr.point for pr in b.probes if pr.verdict == "unreachable"]
            assert len(out) == 1 and not member(*out[0])
        elif b.label == "interior":
            assert set(verdicts) == {"reachable"} and all(member(*p) for p in pts)
        for pr in b.probes:
            if pr.verdict == "reachable":
                assert np.allclose(arm.position(pr.configuration)[0], pr.point, atol=1e-8)


def _annulus(r_in, r_out):
    return lambda x, y: r_in - 1e-12 <= math.hypot(x, y) <= r_out + 1e-12


@pytest.mark.parametrize("l1, l2", [(1.0, 0.6), (0.5, 1.25)])
def test_classify_2r_both_circles_are_boundary(l1, l2):
    ws = workspace(serial_arm([l1, l2]), resolution=12, classify=True)
    assert _labels_by_radius(ws) == {round(l1 + l2, 9): "boundary", round(abs(l1 - l2), 9): "boundary"}
    assert all(b.label == "boundary" for b in ws.images)
    _check_certificates(ws, _annulus(abs(l1 - l2), l1 + l2))
    # the outward probe of the outer circle, the inward one of the inner circle, proved out
    for b in ws.images:
        (out,) = [pr.point for pr in b.probes if pr.verdict == "unreachable"]
        r, r_out = np.hypot(*b.sample), np.hypot(*out)
        assert (r_out > r) == (r > abs(l1 - l2) + 1e-9)


def test_classify_2r_equal_links_the_centre_is_interior():
    """l1 = l2: the folded arm maps to the centre of the disc of radius 2, an interior point."""
    ws = workspace(serial_arm([1.0, 1.0]), resolution=12, classify=True)
    assert _labels_by_radius(ws) == {2.0: "boundary", 0.0: "interior"}
    _check_certificates(ws, _annulus(0.0, 2.0))


def test_classify_3r_interior_circles():
    """Links 1, 0.8, 0.5: the disc of radius 2.3 (inner radius max(0, 1 - 1.3) = 0); the
    collinear circles of radii 0.3, 0.7, 1.3 lie inside it."""
    lengths = (1.0, 0.8, 0.5)
    assert inner_radius(lengths) == 0
    ws = workspace(serial_arm(lengths), resolution=12, classify=True)
    assert _labels_by_radius(ws) == {2.3: "boundary", 1.3: "interior", 0.7: "interior", 0.3: "interior"}
    assert ws.stats["classification"]["sets"] == {"boundary": 1, "interior": 3, "mixed": 0, "undecided": 0}
    _check_certificates(ws, _annulus(0.0, 2.3))


def test_classify_3r_inner_boundary():
    """Links 2, 0.6, 0.5 (l1 > l2 + l3): the annulus 0.9 <= r <= 3.1; the circles 1.9, 2.1 inside."""
    lengths = (2.0, 0.6, 0.5)
    assert inner_radius(lengths) == pytest.approx(0.9)
    ws = workspace(serial_arm(lengths), resolution=12, classify=True)
    assert _labels_by_radius(ws) == {3.1: "boundary", 0.9: "boundary", 2.1: "interior", 1.9: "interior"}
    _check_certificates(ws, _annulus(0.9, 3.1))


def test_classify_2r_elbow_limits():
    """Shoulder a whole turn, elbow in [-0.5, 2]: r(θ2) = sqrt(l1² + l2² + 2 l1 l2 cos θ2) is
    largest at θ2 = 0 and smallest at θ2 = 2 (|2| > |-0.5|), so W is the annulus r(2) <= r <=
    l1 + l2. The limit θ2 = -0.5 gives the circle r(0.5) inside it, reached from both sides
    by θ2 near +0.5: interior. The limit θ2 = 2: the inner boundary."""
    l1, l2 = 1.0, 0.6
    r = lambda t: math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(t))
    ws = workspace(serial_arm([l1, l2], limits=[None, (-0.5, 2.0)]), resolution=12, classify=True)
    kinds = {round(_set_radius(ws, k), 9): (s.kind, tuple(s.face.items()), ws.set_label(k))
             for k, s in enumerate(ws.sets)}
    assert kinds == {round(l1 + l2, 9): ("singular", (), "boundary"),
                     round(r(0.5), 9): ("edge", (("q2", "lower"),), "interior"),
                     round(r(2.0), 9): ("edge", (("q2", "upper"),), "boundary")}
    _check_certificates(ws, _annulus(r(2.0), l1 + l2))


def test_classify_2r_shoulder_and_elbow_limits():
    """planar-2r-limits.urdf (shoulder in [-0.5, 2], elbow in [-2, 1.5], links 1, 0.6): the
    elbow-up limit arc (elbow = 1.5, polar angle φ = θ1 + β, β = atan2(l2 sin 1.5, l1 + l2 cos 1.5))
    has W outside it (elbow just below 1.5), and W inside it exactly where the elbow-down
    configuration of the same point, shoulder φ + β = θ1 + 2β, is within the shoulder's
    limit: the piece is interior for θ1 < 2 - 2β, boundary beyond. The straight arm
    (outer circle) and the elbow-down limit arc (the smallest radius) bound W all along."""
    arm = load_arm(MODELS / "robots" / "planar-2r-limits.urdf")
    l1, l2 = 1.0, 0.6
    (s_lo, e_lo), (s_hi, e_hi) = arm.ranges()[0], arm.ranges()[1]
    ws = workspace(arm, resolution=24, classify=True)
    labels = {(s.kind, tuple(s.face.items())): ws.set_label(k) for k, s in enumerate(ws.sets)}
    assert labels == {("singular", ()): "boundary", ("edge", (("elbow", "lower"),)): "boundary",
                      ("edge", (("elbow", "upper"),)): "mixed", ("edge", (("shoulder", "lower"),)): "mixed",
                      ("edge", (("shoulder", "upper"),)): "mixed"}
    beta = math.atan2(l2 * math.sin(e_hi), l1 + l2 * math.cos(e_hi))
    switch = s_hi - 2 * beta
    (k,) = [k for k, s in enumerate(ws.sets) if s.face == {"elbow": "upper"}]
    checked = 0
    for b in ws.images:
        if b.set != k or b.lo[0] - 1e-3 < switch < b.hi[0] + 1e-3:
            continue
        assert b.label == ("interior" if b.hi[0] < switch else "boundary"), (b.lo, b.hi)
        checked += 1
    assert checked > 20

    def member(x, y):
        c = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        if abs(c) > 1 + 1e-12:
            return False
        for sign in (1, -1):
            t2 = sign * math.acos(max(-1.0, min(1.0, c)))
            t1 = math.atan2(y, x) - math.atan2(l2 * math.sin(t2), l1 + l2 * math.cos(t2))
            t1 = s_lo + (t1 - s_lo + 1e-12) % (2 * math.pi) - 1e-12
            if t1 <= s_hi + 1e-12 and e_lo - 1e-12 <= t2 <= e_hi + 1e-12:
                return True
        return False

    _check_certificates(ws, member)


def test_classify_cut_short_never_claims_boundary():
    """A deadline already passed: no emptiness proof runs, so no piece is boundary (the probes
    reached still make interior pieces), the classification says it was cut short, and the
    command exits 3."""
    import time

    ws = workspace(serial_arm([1.0, 0.8, 0.5]), resolution=8)
    classify_boundary(ws, deadline=time.perf_counter())
    st = ws.stats["classification"]
    assert st["cut_short"] and st["boundary"] == 0 and st["solves"] == 0
    assert {ws.set_label(k) for k in range(4)} == {"interior", "undecided"}
    assert st["undecided"] == sum(b.set == 1 for b in ws.images)   # the outer circle's pieces


def test_cli_classify_json_table_plot(capsys, tmp_path):
    from cuik.__main__ import main

    png = tmp_path / "ws.png"
    assert main(["singular", str(MODELS / "robots/planar3r.urdf"), "--workspace", "--classify", "--json",
                 "--resolution", "8", "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["classified"] and doc["delta"] == pytest.approx(1e-3 * 4.6, rel=0.05)
    # the fields of the unclassified document are all there
    assert {"model", "kind", "point", "joints", "ranges", "complete", "width", "sets", "images", "stats"} <= set(doc)
    assert sorted(s["label"] for s in doc["sets"]) == ["boundary", "interior", "interior", "interior"]
    st = doc["stats"]["classification"]
    assert st["boundary"] + st["interior"] + st["undecided"] == len(doc["images"])
    for b in doc["images"]:
        assert b["label"] == doc["sets"][b["set"]]["label"] and len(b["probes"]) == 2
        if b["label"] == "boundary":
            (out,) = [p["point"] for p in b["probes"] if p["verdict"] == "unreachable"]
            assert math.hypot(*out) > 2.3
    assert png.stat().st_size > 10_000
    # unclassified: no label fields
    assert main(["singular", str(MODELS / "robots/planar-2r.urdf"), "--workspace", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["classified"] is False and "label" not in doc["images"][0] and "delta" not in doc
    # the table: each set's label, and the counts
    assert main(["singular", str(MODELS / "robots/planar-2r.urdf"), "--workspace", "--classify",
                 "--resolution", "8"]) == 0
    out = capsys.readouterr().out
    assert out.count("; boundary (") == 2 and "sets: 2 boundary, 0 interior, 0 mixed, 0 undecided" in out


def test_cli_classify_without_workspace(capsys):
    from cuik.__main__ import main

    assert main(["singular", str(MODELS / "robots/planar3r.urdf"), "--classify"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--classify" in err and "--workspace" in err
