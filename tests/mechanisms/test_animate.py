"""Animations (issue 22, item 4): the README's example, read back frame by frame.

The README's ``cuik plan ... --animate four-bar-plan.gif`` is run as written (the file
put in a temporary directory); the GIF is read back with pillow: as many frames as
:func:`mechanisms.animate.frames` takes from the path, each a different picture. The
frames' configurations (the path's, from ``--json``) close the loop (the closed form's
residual), and :func:`mechanisms.animate.animate` on them draws, in every frame, the
four pivots at the link lengths apart (the drawn loop closes) with the ground pivots
fixed.
"""

from __future__ import annotations

import json
import math
import re
import shlex

import numpy as np
import pytest
from PIL import Image, ImageChops

from mechanisms.animate import animate, frames
from tests.helpers import closed_forms as cf
from tests.helpers.paths import MODELS, ROOT

LENGTHS = cf.four_bar_lengths(4.0, 1.5, 3.5, 3.0)      # four-bar-curve: ground, crank, coupler, rocker


def _readme_example() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    (line,) = [m for m in re.findall(r"^cuik plan .*--animate \S+$", text, flags=re.M)]
    return shlex.split(line)[1:]


def test_the_readme_animation_frame_by_frame(tmp_path, capsys, monkeypatch):
    from cuik.__main__ import main

    argv = _readme_example()
    gif = argv[argv.index("--animate") + 1]
    assert gif.endswith(".gif") and argv[1].startswith("models/")
    monkeypatch.chdir(ROOT)
    argv[argv.index("--animate") + 1] = str(tmp_path / gif)
    assert main(argv + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    path = np.array(doc["path"])
    chosen = path[frames(path)]
    # every frame's configuration closes the loop
    assert all(cf.four_bar_residual(x, LENGTHS) <= 1e-9 for x in chosen)
    im = Image.open(tmp_path / gif)
    assert im.format == "GIF" and im.n_frames == len(chosen) >= 10
    pictures = []
    for k in range(im.n_frames):
        im.seek(k)
        pictures.append(im.convert("RGB"))
    # the mechanism moves: consecutive frames differ
    assert all(ImageChops.difference(a, b).getbbox() is not None for a, b in zip(pictures[:-1], pictures[1:]))


def test_every_drawn_frame_closes_the_loop(tmp_path):
    from cuik.app.loading import load_model

    model = load_model(MODELS / "linkages/four-bar-curve.toml")
    mech = model.extra["mechanism"]
    pts = cf.four_bar_sample(LENGTHS, 30)
    path = pts[:40]     # configurations of the closed form, each closing the loop
    out = animate(mech, path, tmp_path / "a.gif", max_frames=12)
    assert len(out.configurations) == len(out.drawn) == Image.open(out.file).n_frames == 12
    for x, drawn in zip(out.configurations, out.drawn):
        assert cf.four_bar_residual(x, LENGTHS) <= 1e-9
        o2, a, b, o4 = cf.four_bar_joints(x, LENGTHS)
        # the drawn pivots: the crank's, coupler's and rocker's ends, where the closed form puts them
        for body, ends in (("crank", (o2, a)), ("coupler", (a, b)), ("rocker", (b, o4))):
            p = drawn[body]
            assert np.allclose(p[0], ends[0], atol=1e-9) and np.allclose(p[-1], ends[1], atol=1e-9)
            assert math.isclose(float(np.linalg.norm(p[-1] - p[0])), float(np.linalg.norm(ends[1] - ends[0])),
                                abs_tol=1e-9)
        assert np.allclose(drawn["ground"], [[0.0, 0.0], [4.0, 0.0]], atol=1e-12) or np.allclose(
            drawn["ground"], [[4.0, 0.0], [0.0, 0.0]], atol=1e-12)


def test_html_and_bad_files(tmp_path):
    from cuik.app.loading import load_model
    from cuik.core.errors import CuikInputError

    mech = load_model(MODELS / "linkages/four-bar-curve.toml").extra["mechanism"]
    path = cf.four_bar_sample(LENGTHS, 8)[:6]
    out = animate(mech, path, tmp_path / "a.html")
    text = out.file.read_text()
    assert text.count("data:image/png;base64") == 6 or text.count("image/png") >= 6
    for bad in ("a.avi", "missing/a.gif"):
        with pytest.raises(CuikInputError):
            animate(mech, path, tmp_path / bad)


def test_trace_animate_refuses_bad_files_at_once(tmp_path, capsys):
    from cuik.__main__ import main

    path = str(MODELS / "linkages/four-bar-curve.toml")
    for argv, flag in (([path, "--animate", str(tmp_path / "a.avi")], "--animate"),
                       ([path, "--animate", str(tmp_path / "no/a.gif")], "--animate"),
                       ([path, "--animate", str(tmp_path / "a.gif"), "--branch", "0"], "--branch"),
                       ([str(MODELS / "robots/puma560-ik.toml"), "--animate", str(tmp_path / "a.gif")], "")):
        assert main(["trace", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err


@pytest.mark.slow
def test_trace_animate_draws_the_branch(tmp_path, capsys):
    from cuik.__main__ import main

    gif = tmp_path / "branch.gif"
    path = str(MODELS / "linkages/four-bar-curve.toml")
    assert main(["trace", path, "--json", "--animate", str(gif), "--branch", "2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    points = np.array(doc["branches"][1]["points"])
    chosen = points[frames(points)]
    assert Image.open(gif).n_frames == len(chosen)
    assert all(cf.four_bar_residual(x, LENGTHS) <= 1e-9 for x in chosen)
