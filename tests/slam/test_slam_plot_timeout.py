"""``cuik slam --plot`` within ``--timeout``: the picture drawn after the output is
bounded too (:func:`cuik.app.deadline.draw_within`): a drawing the limit stops leaves
no file, a one-line note, exit 3, and the boxes printed before stay printed; a fast
one under a generous timeout is written, exit 0."""

import json
import time
from pathlib import Path

import pytest

from cuik.__main__ import main
from cuik.app.deadline import hard_limit
from tests.helpers import MODELS

pytest.importorskip("matplotlib")

LOBBY = str(MODELS / "slam" / "lobby.toml")


@pytest.fixture
def clock_from_now(monkeypatch):
    """The command's clock starts at the call (not at this process's start, as ``cuik slam``
    counts it: pytest may have begun less than a minute ago)."""
    import slam.cli

    monkeypatch.setattr(slam.cli, "command_start", time.perf_counter)


def test_slam_plot_within_the_timeout(tmp_path, capsys, monkeypatch, clock_from_now):
    import slam.plot

    begun = []

    def slow_draw(runs, file, **kwargs):
        begun.append(time.perf_counter())
        Path(file).write_text("half a picture")
        time.sleep(30)

    monkeypatch.setattr(slam.plot, "draw", slow_draw)
    png = tmp_path / "lobby.png"
    t = time.perf_counter()
    code = main(["slam", LOBBY, "--json", "--steps", "5", "--no-landmarks", "--plot", str(png), "--timeout", "4"])
    seconds = time.perf_counter() - t
    out, err = capsys.readouterr()
    assert code == 3 and seconds < hard_limit(4) + 0.6 and begun and not png.exists()
    assert err == f"cuik: note: {png}: the timeout came while it was drawn: not written\n"
    doc = json.loads(out)   # the boxes, written before
    assert doc["steps"] == 5 and len(doc["poses"]) == 5 and doc["stats"]["complete"]


def test_slam_fast_plot_under_a_generous_timeout(tmp_path, capsys, clock_from_now):
    png = tmp_path / "lobby.png"
    assert main(["slam", LOBBY, "--steps", "5", "--no-landmarks", "--plot", str(png), "--timeout", "60"]) == 0
    out, err = capsys.readouterr()
    assert png.stat().st_size > 1000 and out.startswith("scenario lobby") and "not" not in err


def test_slam3d_plot_within_the_timeout(tmp_path, capsys, monkeypatch, clock_from_now):
    import slam.cli3d

    begun = []

    def slow_draw(poses, landmarks, file, **kwargs):
        begun.append(time.perf_counter())
        Path(file).write_text("half a picture")
        time.sleep(30)

    monkeypatch.setattr(slam.cli3d, "draw3d", slow_draw)
    png = tmp_path / "sphere.png"
    t = time.perf_counter()
    code = main(["slam", str(MODELS / "slam" / "sphere2500-100.txt"), "--json", "--steps", "20",
                 "--plot", str(png), "--timeout", "4"])
    seconds = time.perf_counter() - t
    out, err = capsys.readouterr()
    assert code == 3 and seconds < hard_limit(4) + 0.6 and begun and not png.exists()
    assert err == f"cuik: note: {png}: the timeout came while it was drawn: not written\n"
    doc = json.loads(out)   # the boxes, written before
    assert doc["dimension"] == 3 and doc["steps"] == 20 and len(doc["poses"]) == 20
