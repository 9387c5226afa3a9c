"""Spatial linkage files (issue 22, item 1): revolute, prismatic, spherical and universal joints in 3-D.

Every truth here is computed in the test, in 50-digit arithmetic (mpmath), from the
decimals the model file writes, with none of cuik's code:

- the RSSR spatial four-bar (``models/linkages/rssr.toml``, and random ones): its output
  angle from the closed form, ``|A - B(φ)|² = L²`` written ``P cos φ + Q sin φ + R = 0``,
  a quadratic in ``t = tan(φ/2)``; then the Hooke joint's two angles and the ball's Z-Y-X
  angles of each configuration;
- the Cardan (Hooke) joint between two shafts at an angle β: ``tan θ1 = tan θ2 · cos β``;
- a planar slider-crank turned into a tilted plane: the planar model's own solutions.
"""

from __future__ import annotations

import math
import textwrap
import tomllib
from types import SimpleNamespace

import mpmath as mp
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from cuik import solve
from cuik.app.loading import load_model
from cuik.core.errors import ModelError
from tests.helpers.mechanisms import MODELS
from tests.mechanisms.test_exact_numbers import holds

DPS = 50  # the digits of the reference arithmetic

RSSR = MODELS / "linkages/rssr.toml"


# -- the reference: rotations, Z-Y-X angles and the RSSR's closed form, in mpmath -------------------

def vec(v) -> mp.matrix:
    """A 3-vector of decimals (strings, written as in the file) or mpmath numbers."""
    return mp.matrix([mp.mpf(c) for c in v])


def cross(a, b) -> mp.matrix:
    return mp.matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def rot(axis, q) -> mp.matrix:
    """Rodrigues: ``Rot(u, q) = I + sin q [u]× + (1 - cos q) [u]×²``, ``u`` the unit axis."""
    u = axis / mp.norm(axis)
    k = mp.matrix([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return mp.eye(3) + mp.sin(q) * k + (1 - mp.cos(q)) * k * k


def zyx(m) -> tuple:
    """The angles ``(a, b, c)``, ``b ∈ [-π/2, π/2]``, of ``m = Rz(a) Ry(b) Rx(c)``:
    ``m20 = -sin b``, ``(m10, m00) = cos b (sin a, cos a)``, ``(m21, m22) = cos b (sin c, cos c)``."""
    return mp.atan2(m[1, 0], m[0, 0]), mp.asin(-m[2, 0]), mp.atan2(m[2, 1], m[2, 2])


def angle_about(axis, frm, to):
    """The angle ``q`` of ``Rot(axis, q)`` taking ``frm`` to ``to`` (their parts across the axis)."""
    u = axis / mp.norm(axis)
    f, t = frm - dot(frm, u) * u, to - dot(to, u) * u
    return mp.atan2(dot(cross(f, t), u), dot(f, t))


def trig_roots(p, q, r) -> list:
    """The roots ``φ ∈ (-π, π]`` of ``p cos φ + q sin φ + r = 0``: with ``t = tan(φ/2)``,
    ``cos φ = (1 - t²)/(1 + t²)``, ``sin φ = 2t/(1 + t²)``, the quadratic
    ``(r - p) t² + 2 q t + (r + p) = 0`` (a root at φ = π where ``r - p = 0``)."""
    a, b, c = r - p, 2 * q, r + p
    disc = b * b - 4 * a * c
    if disc < 0:
        return []
    if a == 0:
        return [mp.pi] + ([2 * mp.atan(-c / b)] if b != 0 else [])
    return [2 * mp.atan((-b + s * mp.sqrt(disc)) / (2 * a)) for s in (1, -1)]


def rssr_outputs(d: dict) -> list:
    """The RSSR's output angles: ``A = Rz(θ) (r, 0, 0)``, ``B(φ) = b0 + Rot(u2, φ) e``, and
    ``|A - B(φ)|² = L²``, i.e. ``2 w·e⊥ cos φ + 2 w·(u × e⊥) sin φ + (L² - |w|² - |e|² + 2 w·e∥) = 0``
    with ``w = A - b0``, ``u`` the unit rocker axis, ``e = e∥ + e⊥`` along and across it."""
    a = rot(vec([0, 0, 1]), mp.mpf(d["theta"])) * vec([d["r"], 0, 0])
    w, e, u = a - vec(d["b0"]), vec(d["e"]), vec(d["u2"]) / mp.norm(vec(d["u2"]))
    e_par = dot(e, u) * u
    e_perp = e - e_par
    length2 = dot(vec(d["d"]), vec(d["d"]))
    return trig_roots(2 * dot(w, e_perp), 2 * dot(w, cross(u, e_perp)),
                      length2 - dot(w, w) - dot(e, e) + 2 * dot(w, e_par))


def rssr_configurations(d: dict) -> list[dict]:
    """Every configuration ``{A.z, A.y, A.x, B.1, B.2, O4}`` of the R-S-U-R chain of the model.

    For an output angle φ: the rocker turns ``R_r = Rot(u2, φ)``, the crank ``Rz(θ)``; the
    coupler's vector ``d`` (its frame) must be ``g = R_rᵀ (B - A)`` seen from the rocker. The
    Hooke joint ``R_r = R_c Rot(u, q1) Rot(v, q2)`` gives ``d = Rot(u, q1) Rot(v, q2) g``: the
    component along ``u`` is kept, ``u · Rot(v, q2) g = u · d``, an equation in ``q2`` of the
    form above (two roots), then ``q1`` turns ``Rot(v, q2) g`` onto ``d``. The ball joint is
    ``Rz(θ)ᵀ R_c = Rz(a) Ry(b) Rx(c)``.
    """
    out = []
    crank = rot(vec([0, 0, 1]), mp.mpf(d["theta"]))
    a_pt = crank * vec([d["r"], 0, 0])
    u, v, dd = vec(d["u"]), vec(d["v"]), vec(d["d"])
    un, vn = u / mp.norm(u), v / mp.norm(v)
    for phi in rssr_outputs(d):
        r_r = rot(vec(d["u2"]), phi)
        b_pt = vec(d["b0"]) + r_r * vec(d["e"])
        g = r_r.T * (b_pt - a_pt)
        g_par = dot(g, vn) * vn
        g_perp = g - g_par
        for q2 in trig_roots(dot(un, g_perp), dot(un, cross(vn, g_perp)), dot(un, g_par) - dot(un, dd)):
            h = rot(v, q2) * g
            q1 = angle_about(u, h, dd)
            r_c = r_r * (rot(u, q1) * rot(v, q2)).T
            za, yb, xc = zyx(crank.T * r_c)
            out.append({"A.z": za, "A.y": yb, "A.x": xc, "B.1": q1, "B.2": q2, "O4": phi})
    return out


def closes(d: dict, q: dict) -> float:
    """How far the configuration ``q`` is from closing the chain (both ends of the coupler)."""
    crank = rot(vec([0, 0, 1]), mp.mpf(d["theta"]))
    ball = rot(vec([0, 0, 1]), q["A.z"]) * rot(vec([0, 1, 0]), q["A.y"]) * rot(vec([1, 0, 0]), q["A.x"])
    r_c = crank * ball
    r_r = r_c * rot(vec(d["u"]), q["B.1"]) * rot(vec(d["v"]), q["B.2"])
    b_from_a = crank * vec([d["r"], 0, 0]) + r_c * vec(d["d"])
    b_from_o4 = vec(d["b0"]) + rot(vec(d["u2"]), q["O4"]) * vec(d["e"])
    return float(max(mp.norm(b_from_a - b_from_o4), mp.mnorm(r_r - rot(vec(d["u2"]), q["O4"]), 1)))


def dims_of(path) -> dict:
    """The RSSR's numbers as the file writes them (decimal strings)."""
    data = tomllib.loads(path.read_text(), parse_float=str)
    j = {x["name"]: x for x in data["joints"]}
    return {"theta": j["O2"]["angle"], "r": j["A"]["points"][0][0], "d": j["B"]["points"][0],
            "e": j["B"]["points"][1], "u": j["B"]["axis"], "v": j["B"]["axis2"],
            "b0": j["O4"]["points"][0], "u2": j["O4"]["axis"]}


def output_holds(result, store, phi) -> bool:
    """True when some cluster's ``O4`` interval holds the angle ``phi`` (modulo 2π), exactly."""
    k = store.names.index("O4")
    with mp.workdps(DPS):
        for c in result.solutions:
            lo, hi = mp.mpf(float(c.lo[k])), mp.mpf(float(c.hi[k]))
            x = phi - 2 * mp.pi * mp.floor((phi - lo) / (2 * mp.pi))
            if x <= hi:
                return True
    return False


# -- the shipped RSSR -------------------------------------------------------------------------

def test_the_shipped_rssr_against_its_closed_form():
    model = load_model(RSSR)
    assert model.store.names == ["A.z", "A.y", "A.x", "B.1", "B.2", "O4"]
    result = solve(model.store, **model.solve_options)
    with mp.workdps(DPS):
        d = dims_of(RSSR)
        outputs = rssr_outputs(d)
        truths = rssr_configurations(d)
        assert all(closes(d, q) < 1e-40 for q in truths)   # the reference closes the chain
    # the closed form: two output angles at this crank angle, each reached twice (the Hooke
    # joint's cross turned by a half-turn): 4 configurations, every one certified
    assert [round(float(p), 4) for p in sorted(outputs)] == [-1.7758, -0.0948]
    assert len(truths) == 4
    assert result.status.value == "solved"
    assert len(result.solutions) == 4 and all(c.certified for c in result.solutions)
    for phi in outputs:
        assert output_holds(result, model.store, phi)
    # each truth lies in a cluster (exactly, 50 digits), and each cluster holds one truth
    for q in truths:
        assert holds(result, model.store, q), q
    for c in result.solutions:
        assert sum(holds(SimpleNamespace(solutions=[c]), model.store, q) for q in truths) == 1


def test_a_shipped_rssr_box_is_tight():
    # the certified boxes are the rounding of the 40-digit constants, not a coarse cover
    model = load_model(RSSR)
    result = solve(model.store, **model.solve_options)
    assert max(float(max(c.hi - c.lo)) for c in result.solutions) < 1e-12


# -- random RSSRs: the closed form's output angles lie in the output boxes ----------------------

TEMPLATE = """\
kind = "linkage"
name = "random-rssr"
space = "spatial"

[[joints]]
name = "O2"
type = "revolute"
bodies = ["ground", "crank"]
axis = [0, 0, 1]
angle = {theta}

[[joints]]
name = "A"
type = "spherical"
bodies = ["crank", "coupler"]
points = [[{r}, 0, 0], [0, 0, 0]]

[[joints]]
name = "B"
type = "universal"
bodies = ["coupler", "rocker"]
points = [{d}, {e}]
axis = {u}
axis2 = {v}

[[joints]]
name = "O4"
type = "revolute"
bodies = ["ground", "rocker"]
points = [{b0}, [0, 0, 0]]
axis = {u2}
"""


def decimal(x, places: int = 3) -> str:
    """``x`` rounded to a decimal string (the file's number and the reference's are one)."""
    return f"{round(float(x), places):.{places}f}"


def text_vector(v) -> str:
    return "[" + ", ".join(v) + "]"


def _long_enough(v: tuple) -> tuple:
    """``v`` (hundredths), or, when it is shorter than 1/2, ``v`` with 1.5 added to its first component."""
    return v if sum(c * c for c in v) > 2500 else (v[0] + 150, v[1], v[2])


#: vectors of decimals with two places, at least 1/2 long
vectors = st.tuples(*[st.integers(-250, 250)] * 3).map(_long_enough).map(lambda v: [f"{c / 100:.2f}" for c in v])


@st.composite
def rssr_dims(draw) -> dict:
    """A crank ``r`` at angle θ about z; a rocker about ``u2`` at ``b0``, its end ``e``; the coupler
    ``d = λ δ`` with ``λ`` chosen so that the coupler's length lies between the least and the
    greatest distance from ``A`` to the circle ``B(φ)`` (so the chain closes); the Hooke joint's
    axes ``u = δ × k``, ``v = δ × u`` across the coupler (``u × v ∥ d``: every direction reached)."""
    d = {"theta": decimal(draw(st.floats(-3.1, 3.1))), "r": decimal(draw(st.floats(0.5, 2.0))),
         "b0": draw(vectors), "u2": draw(vectors), "e": draw(vectors)}
    delta, k = draw(vectors), draw(vectors)
    with mp.workdps(DPS):
        dv, kv = vec(delta), vec(k)
        u = cross(dv, kv)
        assume(mp.norm(u) > 0.3 * mp.norm(dv) * mp.norm(kv))   # δ, k far from parallel
        v = cross(dv, u)
        # the distance from A to B(φ) over the circle, sampled: its least and greatest values
        a = rot(vec([0, 0, 1]), mp.mpf(d["theta"])) * vec([d["r"], 0, 0])
        far = [mp.norm(a - vec(d["b0"]) - rot(vec(d["u2"]), 2 * mp.pi * i / 64) * vec(d["e"])) for i in range(64)]
        lo, hi = min(far), max(far)
        assume(hi - lo > 0.2)
        length = lo + draw(st.floats(0.2, 0.8)) * (hi - lo)
        lam = length / mp.norm(dv)
    d["d"] = [decimal(lam * mp.mpf(c), 6) for c in delta]
    d["u"], d["v"] = [decimal(c, 6) for c in u], [decimal(c, 6) for c in v]
    return d


def write_rssr(tmp_path, d: dict):
    path = tmp_path / "rssr.toml"
    path.write_text(TEMPLATE.format(theta=d["theta"], r=d["r"], **{k: text_vector(d[k])
                                                                   for k in ("d", "e", "u", "v", "b0", "u2")}))
    return path


_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                       HealthCheck.filter_too_much])


def check_random_rssr(tmp_path, d: dict) -> None:
    """Solve the RSSR ``d``: its closed-form output angles, and its whole configurations, lie in
    the boxes (exactly, 50 digits), certified or not."""
    with mp.workdps(DPS):
        outputs = rssr_outputs(d)
        truths = rssr_configurations(d)
        gaps = [abs(mp.sin((p - q) / 2)) for i, p in enumerate(outputs) for q in outputs[i + 1:]]
        # away from a double root and from the ball joint's gimbal lock, where boxes multiply
        assume(len(outputs) == 2 and min(gaps) > 0.02 and all(abs(q["A.y"]) < 1.45 for q in truths))
        assert all(closes(d, q) < 1e-35 for q in truths)
    model = load_model(write_rssr(tmp_path, d))
    result = solve(model.store, max_boxes=20000, **model.solve_options)
    event(f"{len(result.solutions)} clusters, {sum(c.certified for c in result.solutions)} certified")
    for phi in outputs:
        assert output_holds(result, model.store, phi), (phi, d)
    for q in truths:
        assert holds(result, model.store, q), (q, d)


@settings(max_examples=2, **_SETTINGS)
@given(d=rssr_dims())
def test_random_rssr_outputs_lie_in_the_boxes(tmp_path, d):
    # about 3 s an example (1.3 s to build the equations, 1.7 s to solve): two here, 30 below
    check_random_rssr(tmp_path, d)


@pytest.mark.slow
@settings(max_examples=30, **_SETTINGS)
@given(d=rssr_dims())
def test_many_random_rssrs(tmp_path, d):
    check_random_rssr(tmp_path, d)


# -- a Hooke joint between two shafts -------------------------------------------------------------

CARDAN = """\
kind = "linkage"
name = "cardan"
space = "spatial"

[[joints]]
name = "in"
type = "revolute"
bodies = ["ground", "shaft1"]
axis = [1, 0, 0]
angle = {theta}

[[joints]]
name = "X"
type = "universal"
bodies = ["shaft1", "shaft2"]
axis = [0, 1, 0]              # the input yoke, across shaft 1
axis2 = [0, 0, 1]             # the output yoke, across shaft 2 and the first yoke

[[joints]]
name = "out"
type = "revolute"
bodies = ["ground", "shaft2"]
axis = [{c}, {s}, 0]          # shaft 2, at the angle beta from shaft 1
"""


@pytest.mark.parametrize("theta, c, s", [("0.9", "0.8", "0.6"), ("-2.3", "0.28", "0.96"), ("0.4", "1", "1")])
def test_a_cardan_joint_turns_its_shaft_by_the_closed_form(tmp_path, theta, c, s):
    # both yokes' axes stay perpendicular: (Rot(x, θ1) y) · (Rot(a2, θ2) z) = 0 with
    # a2 = (cos β, sin β, 0), i.e. sin θ1 cos θ2 - cos θ1 sin θ2 cos β = 0: tan θ1 = tan θ2 cos β,
    # two output angles θ2 and θ2 + π (the output yoke the other way round)
    path = tmp_path / "cardan.toml"
    path.write_text(CARDAN.format(theta=theta, c=c, s=s))
    model = load_model(path)
    assert model.store.names == ["X.1", "X.2", "out"]
    result = solve(model.store, **model.solve_options)
    with mp.workdps(DPS):
        t1, a2 = mp.mpf(theta), vec([c, s, "0"])
        cos_beta = a2[0] / mp.norm(a2)
        t2 = mp.atan2(mp.sin(t1), mp.cos(t1) * cos_beta)   # tan θ2 = tan θ1 / cos β
        truths = []
        for out in (t2, t2 + mp.pi):
            m = rot(vec([1, 0, 0]), t1).T * rot(a2, out)      # = Rot(y, q1) Rot(z, q2)
            q1 = mp.atan2(m[0, 2], m[2, 2])                   # m z = Ry(q1) z = (sin q1, 0, cos q1)
            q2 = angle_about(vec([0, 0, 1]), vec([1, 0, 0]), rot(vec([0, 1, 0]), q1).T * m * vec([1, 0, 0]))
            assert mp.mnorm(rot(vec([0, 1, 0]), q1) * rot(vec([0, 0, 1]), q2) - m, 1) < mp.mpf(10) ** -40
            truths.append({"X.1": q1, "X.2": q2, "out": out})
    assert len(result.solutions) == 2 and all(cl.certified for cl in result.solutions)
    for q in truths:
        assert holds(result, model.store, q), q


# -- revolute and prismatic joints about a general axis: a planar mechanism in a tilted plane --------

#: a rotation with rational entries (thirds): it turns the plane z = 0 onto the plane ⊥ (2, -2, 1)
TILT = ((1, 2, 2), (2, 1, -2), (-2, 2, -1))


def tilted(p) -> str:
    """``TILT p = 3 · (TILT / 3) p``: the point ``p`` of the planar model scaled by 3 and turned."""
    return text_vector([str(sum(TILT[i][k] * p[k] for k in range(3))) for i in range(3)])


def test_a_tilted_slider_crank_has_the_planar_solutions(tmp_path):
    # models/linkages/slider-crank.toml scaled by 3 and turned by TILT / 3 (det 1): every joint
    # axis z becomes (2, -2, -1), the slide (1, 0, 0) becomes (1, 2, -2); the angles are the same
    assert round(float(mp.det(mp.matrix(TILT) / 3)), 12) == 1.0
    z, x = tilted((0, 0, 1)), tilted((1, 0, 0))
    text = textwrap.dedent(f"""\
        kind = "linkage"
        name = "tilted-slider-crank"
        space = "spatial"

        [[joints]]
        name = "O2"
        type = "revolute"
        bodies = ["ground", "crank"]
        axis = {z}
        angle = 0.9

        [[joints]]
        name = "A"
        type = "revolute"
        bodies = ["crank", "rod"]
        points = [{tilted((1, 0, 0))}, [0, 0, 0]]
        axis = {z}

        [[joints]]
        name = "B"
        type = "revolute"
        bodies = ["rod", "slider"]
        points = [{tilted((3, 0, 0))}, [0, 0, 0]]
        axis = {z}

        [[joints]]
        name = "S"
        type = "prismatic"
        bodies = ["ground", "slider"]
        points = [{tilted((0, 0.5, 0))}, [0, 0, 0]]
        axis = {x}
        range = [-15, 15]
        """)
    (tmp_path / "tilted.toml").write_text(text)
    spatial = load_model(tmp_path / "tilted.toml")
    planar = load_model(MODELS / "linkages/slider-crank.toml")
    assert not spatial.extra["mechanism"].planar and spatial.store.names == planar.store.names
    res_s = solve(spatial.store, **spatial.solve_options)
    res_p = solve(planar.store, **planar.solve_options)
    assert len(res_s.solutions) == len(res_p.solutions) == 2 and all(c.certified for c in res_s.solutions)
    # the planar closed form: x_B = cos 0.9 ± sqrt(9 - (0.5 - sin 0.9)²), the slide S = x_B (times 3 here)
    with mp.workdps(DPS):
        for sign in (1, -1):
            xb = mp.cos(mp.mpf("0.9")) + sign * mp.sqrt(9 - (mp.mpf("0.5") - mp.sin(mp.mpf("0.9"))) ** 2)
            a = mp.atan2(mp.mpf("0.5") - mp.sin(mp.mpf("0.9")), xb - mp.cos(mp.mpf("0.9")))
            q = {"A": a - mp.mpf("0.9"), "B": -a, "S": xb}
            assert holds(res_p, planar.store, q)
            assert holds(res_s, spatial.store, {**q, "S": 3 * xb})


def test_a_planar_file_is_read_as_before():
    # no `space`: the planar reader, its planar loop equations (x, y, sin, cos) unchanged
    model = load_model(MODELS / "linkages/four-bar.toml")
    assert model.extra["mechanism"].planar
    assert [e.name for e in model.store.equations] == ["loop[B].x", "loop[B].y", "loop[B].sin", "loop[B].cos"]


# -- bad input: one line, the file and the field ------------------------------------------------

RSSR_TEXT = RSSR.read_text()


def bad(tmp_path, text: str) -> ModelError:
    path = tmp_path / "m.toml"
    path.write_text(text)
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    assert "\n" not in str(err) and err.file == str(path)
    return err


@pytest.mark.parametrize("old, new, field, words", [
    ('type = "spherical"                # unknowns A.z, A.y, A.x', 'type = "ball"', "joints[1].type",
     "'revolute', 'prismatic', 'spherical' or 'universal'"),
    ('axis = [0.0, 0.0, 1.0]\n', '', "joints[0] (O2).axis", "missing field 'axis'"),
    ('axis = [0.0, 0.0, 1.0]', 'axis = [0.0, 0.0, 0.0]', "joints[0] (O2).axis", "zero vector"),
    ('axis = [0.0, 0.0, 1.0]', 'axis = [0.0, 1.0]', "joints[0] (O2).axis", "expected 3 numbers"),
    ('axis2 = [0.0, 1.0, 0.0]           # in the rocker\'s frame\n', '', "joints[2] (B).axis2",
     "missing field 'axis2'"),
    ('axis2 = [0.0, 1.0, 0.0]', 'axis2 = [-2.0, 0.0, 0.0]', "joints[2] (B).axis2", "parallel"),
    ('axis2 = [0.0, 1.0, 0.0]', 'axis2 = [0.0, nan, 0.0]', "joints[2] (B).axis2[1]", "NaN"),
    ('points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]', 'points = [[1.0, 0.0], [0.0, 0.0]]',
     "joints[1] (A).points[0]", "[x, y, z]"),
    ('points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]', 'points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\naxis = [1, 0, 0]',
     "joints[1].axis", "takes no 'axis'"),
    ('points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]', 'points = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nrange = [1, -1]',
     "joints[1] (A).range", "empty range"),
    ('angle = 0.7 ', 'range = [0, 1]\nangle = 0.7 ', "joints[0] (O2).range", "not both"),
    ('space = "spatial"', 'space = "3d"', "space", "'planar' or 'spatial'"),
    ('name = "O4"', 'name = "A.y"', "joints[3] (A.y).name", "used twice"),
])
def test_bad_spatial_input(tmp_path, old, new, field, words):
    assert old in RSSR_TEXT
    err = bad(tmp_path, RSSR_TEXT.replace(old, new, 1))
    assert err.field == field and words in err.message, (err.field, err.message)


def test_a_spherical_joint_in_a_planar_file_says_how(tmp_path):
    text = (MODELS / "linkages/four-bar.toml").read_text().replace('type = "revolute"', 'type = "spherical"', 1)
    err = bad(tmp_path, text)
    assert err.field == "joints[0].type" and 'space = "spatial"' in err.message


@pytest.mark.parametrize("model", [RSSR, MODELS / "linkages/four-bar.toml"], ids=["spatial", "planar"])
def test_a_joint_type_that_is_not_a_name(tmp_path, model):
    text = model.read_text().replace('type = "revolute"', 'type = ["revolute"]', 1)
    assert bad(tmp_path, text).field == "joints[0].type"


def test_a_spatial_prismatic_needs_range_or_offset(tmp_path):
    text = RSSR_TEXT.replace('type = "revolute"                 # the output angle', 'type = "prismatic"')
    err = bad(tmp_path, text)
    assert err.field == "joints[3] (O4).range" and "exactly one of" in err.message


def test_cli_exit_2(tmp_path, capsys):
    from cuik.__main__ import main

    path = tmp_path / "m.toml"
    path.write_text(RSSR_TEXT.replace('axis2 = [0.0, 1.0, 0.0]', 'axis2 = [0.0, 0.0, 0.0]'))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "m.toml" in err and "joints[2] (B).axis2" in err and "Traceback" not in err


# -- the RSSR with two ball joints: the coupler's idle spin, a curve ------------------------------

@pytest.mark.slow
def test_two_ball_joints_leave_the_coupler_spinning(tmp_path):
    # B a ball joint too: 7 unknowns, 6 equations; for each output angle a circle of
    # configurations (the coupler turning about AB). Its cover: 2 clusters, one per output angle
    text = RSSR_TEXT.replace('type = "universal"                # unknowns B.1, B.2', 'type = "spherical"')
    text = text.replace("axis = [1.0, 0.0, 0.0]            # in the coupler's frame\n", "")
    text = text.replace("axis2 = [0.0, 1.0, 0.0]           # in the rocker's frame\n", "")
    (tmp_path / "rssr2.toml").write_text(text)
    model = load_model(tmp_path / "rssr2.toml")
    assert model.extra["mechanism"].dof == 1
    result = solve(model.store, **model.solve_options)
    with mp.workdps(DPS):
        outputs = rssr_outputs(dims_of(RSSR))
    assert result.status.value == "solved" and len(result.solutions) == 2
    k = model.store.names.index("O4")
    for phi in outputs:
        assert output_holds(result, model.store, phi)
    hulls = sorted((float(c.lo[k]), float(c.hi[k])) for c in result.solutions)
    assert hulls[0][1] < hulls[1][0] and all(hi - lo < 0.2 for lo, hi in hulls)   # two separate outputs
    assert not math.isclose(hulls[0][0], hulls[1][0])
