"""Every picture and animation of the mechanism commands within ``--timeout``.

``cuik trace --plot/--animate``, ``cuik plan --animate`` and ``cuik singular
--plot/--animate`` draw after their output, through
:func:`cuik.app.deadline.draw_within`: a drawing that outlasts the limit is stopped
at ``hard_limit(T)``, the file it began removed, a one-line note on stderr, exit
status 3, and the table or JSON printed before stays printed. The slow drawings
here are the commands' own drawing functions replaced by one that writes half a
file and sleeps 30 s (and, for ``trace --animate``, the real animation, which
takes longer than the limit given); a fast one under a generous timeout still
writes its file.
"""

import json
import time
from pathlib import Path

import pytest

from cuik.app.cli import main
from cuik.app.deadline import hard_limit
from tests.helpers import MODELS

pytest.importorskip("matplotlib")

CURVE = str(MODELS / "linkages/four-bar-curve.toml")
CHANGE_POINT = str(MODELS / "linkages/four-bar-change-point.toml")
RPR = str(MODELS / "linkages/3rpr.toml")

#: what the command may take past hard_limit(T): the alarm's re-ring, closing the figure, the note
MARGIN = 0.6


def slow_drawing(at: int):
    """A drawing function that writes half of its file (argument ``at``) and takes 30 s;
    ``.begun`` lists the times it was called."""
    def draw(*args, **kwargs):
        draw.begun.append(time.perf_counter())
        Path(args[at]).write_text("half a picture")
        time.sleep(30)

    draw.begun = []
    return draw


def run(argv, timeout, capsys):
    """``(code, seconds, out, err)`` of ``cuik ARGV --timeout TIMEOUT``, in this process."""
    t = time.perf_counter()
    code = main([*argv, "--timeout", str(timeout)])
    seconds = time.perf_counter() - t
    out, err = capsys.readouterr()
    return code, seconds, out, err


def assert_stopped(code, seconds, err, file: Path, timeout: float, draw=None):
    """The limit stopped the drawing: exit 3, within the limit, the note naming the
    file, no file left (and the drawing had begun, when ``draw`` is given)."""
    assert code == 3
    assert seconds < hard_limit(timeout) + MARGIN, seconds
    assert not file.exists()
    notes = [line for line in err.splitlines() if str(file) in line]
    assert len(notes) == 1 and notes[0].startswith("cuik: note: ") and "not written" in notes[0], err
    if draw is not None:
        assert draw.begun, "the drawing was not begun: the command took the whole limit"
        assert "the timeout came while it was drawn" in notes[0]


def test_trace_plot_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.trace_cli as trace_cli

    draw = slow_drawing(2)
    monkeypatch.setattr(trace_cli, "plot_trace", draw)
    png = tmp_path / "branches.png"
    code, seconds, out, err = run(["trace", CURVE, "--plot", str(png)], 3, capsys)
    assert_stopped(code, seconds, err, png, 3, draw)
    assert "branch 1: closed loop" in out and "branch 2: closed loop" in out   # the table, printed before
    assert "plot written" not in out


def test_trace_animate_within_the_timeout_json(tmp_path, capsys, monkeypatch):
    # the real animation: the gif of a branch takes about 6 s to write here
    gif = tmp_path / "branch.gif"
    code, seconds, out, err = run(["trace", CURVE, "--json", "--animate", str(gif)], 2.5, capsys)
    assert_stopped(code, seconds, err, gif, 2.5)
    doc = json.loads(out)   # the whole document, nothing else on stdout
    assert len(doc["branches"]) == 2 and doc["finished"]


def test_trace_plot_then_animate_the_second_is_stopped(tmp_path, capsys, monkeypatch):
    import mechanisms.animate as animate

    draw = slow_drawing(2)
    monkeypatch.setattr(animate, "animate", draw)
    png, gif = tmp_path / "branches.png", tmp_path / "branch.gif"
    code, seconds, out, err = run(["trace", CURVE, "--plot", str(png), "--animate", str(gif)], 4, capsys)
    assert_stopped(code, seconds, err, gif, 4, draw)
    assert png.stat().st_size > 1000 and f"plot written to {png}" in out   # the picture came in time


def test_a_file_there_before_is_left(tmp_path, capsys, monkeypatch):
    import mechanisms.trace_cli as trace_cli

    monkeypatch.setattr(trace_cli, "plot_trace", slow_drawing(2))
    png = tmp_path / "branches.png"
    png.write_text("an older picture")
    code, seconds, out, err = run(["trace", CURVE, "--plot", str(png)], 3, capsys)
    assert code == 3 and seconds < hard_limit(3) + MARGIN and png.exists()
    assert "not written" in err


def test_plan_animate_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.animate as animate

    draw = slow_drawing(2)
    monkeypatch.setattr(animate, "animate", draw)
    gif = tmp_path / "path.gif"
    code, seconds, out, err = run(["plan", CURVE, "--from", "O2=0.5,B=1", "--to", "O2=2.5,B=1",
                                   "--json", "--animate", str(gif)], 3, capsys)
    assert_stopped(code, seconds, err, gif, 3, draw)
    doc = json.loads(out)
    assert doc["verdict"] == "path" and doc["path"]


def test_singular_plot_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.singular_cli as singular_cli

    draw = slow_drawing(2)
    monkeypatch.setattr(singular_cli, "plot_curve", draw)
    png = tmp_path / "singular.png"
    code, seconds, out, err = run(["singular", CHANGE_POINT, "--plot", str(png)], 3, capsys)
    assert_stopped(code, seconds, err, png, 3, draw)
    assert "singular" in out and out.startswith("model four-bar-change-point")


def test_singular_3rpr_plot_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.singular_cli as singular_cli

    draw = slow_drawing(3)
    monkeypatch.setattr(singular_cli, "plot_parallel", draw)
    png = tmp_path / "3rpr.png"
    code, seconds, out, err = run(["singular", RPR, "--resolution", "8", "--json", "--plot", str(png)], 2,
                                  capsys)
    assert_stopped(code, seconds, err, png, 2, draw)
    assert json.loads(out)["kind"] == "parallel"


@pytest.mark.slow   # the 3-RPR's singularity-free path needs the default grid: about 4 s
def test_singular_3rpr_animate_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.singular_cli as singular_cli

    draw = slow_drawing(4)
    monkeypatch.setattr(singular_cli, "animate_change", draw)
    gif = tmp_path / "change.gif"
    code, seconds, out, err = run(["singular", RPR, "--json", "--animate", str(gif)], 7, capsys)
    assert_stopped(code, seconds, err, gif, 7, draw)
    assert any(link["verdict"] == "path" for link in json.loads(out)["links"])


def test_fast_drawings_under_a_generous_timeout_are_written(tmp_path, capsys):
    png = tmp_path / "branches.png"
    code, _, out, err = run(["trace", CURVE, "--plot", str(png)], 60, capsys)
    assert code == 0 and png.stat().st_size > 1000 and f"plot written to {png}" in out and not err
    png = tmp_path / "singular.png"
    code, _, out, err = run(["singular", CHANGE_POINT, "--plot", str(png)], 60, capsys)
    assert code == 0 and png.stat().st_size > 1000 and f"plot written to {png}" in out and not err


def test_workspace_plot_within_the_timeout(tmp_path, capsys, monkeypatch):
    import mechanisms.workspace as workspace

    draw = slow_drawing(1)
    monkeypatch.setattr(workspace, "plot_workspace", draw)
    png = tmp_path / "ws.png"
    code, seconds, out, err = run(["singular", str(MODELS / "robots/planar-2r.urdf"), "--workspace", "--json",
                                   "--plot", str(png)], 3, capsys)
    assert_stopped(code, seconds, err, png, 3, draw)
    doc = json.loads(out)   # the workspace's sets, written before
    assert doc["kind"] == "workspace" and doc["complete"] and len(doc["sets"]) == 2
