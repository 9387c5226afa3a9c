"""cuik.app.deadline.draw_within: the one bound of every command's --plot and --animate.

A drawing the limit stops leaves no new file (a file there before is left), a
one-line note naming it, and False (the command then exits 3); a drawing the time is
already up for is not begun; Ctrl-C is the same as the limit; a drawing in time,
or without a limit, returns True with its file.
"""

import time
from pathlib import Path

from cuik.app.deadline import draw_within, hard_limit


def half_then_sleep(file, seconds=30.0, calls=None):
    def draw():
        if calls is not None:
            calls.append(time.perf_counter())
        Path(file).write_text("half a picture")
        time.sleep(seconds)
    return draw


def test_a_drawing_the_limit_stops_leaves_no_file(tmp_path, capsys):
    file = tmp_path / "p.png"
    t = time.perf_counter()
    assert not draw_within(file, half_then_sleep(file), t, 0.2)
    assert time.perf_counter() - t < hard_limit(0.2) + 0.3
    assert not file.exists()
    assert capsys.readouterr().err == f"cuik: note: {file}: the timeout came while it was drawn: not written\n"


def test_a_file_there_before_is_left(tmp_path, capsys):
    file = tmp_path / "p.png"
    file.write_text("an older picture")
    assert not draw_within(file, half_then_sleep(file), time.perf_counter(), 0.2)
    assert file.exists() and "not written" in capsys.readouterr().err


def test_no_time_left_the_drawing_is_not_begun(tmp_path, capsys):
    file, calls = tmp_path / "p.png", []
    started = time.perf_counter() - 10   # a command of 5 s that began 10 s ago
    assert not draw_within(file, half_then_sleep(file, calls=calls), started, 5)
    assert not calls and not file.exists()
    assert capsys.readouterr().err == f"cuik: note: {file}: the timeout came before it was drawn: not written\n"


def test_ctrl_c_while_drawn(tmp_path, capsys):
    file = tmp_path / "p.gif"

    def draw():
        file.write_text("half an animation")
        raise KeyboardInterrupt

    assert not draw_within(file, draw, time.perf_counter(), None)
    assert not file.exists()
    assert capsys.readouterr().err == f"cuik: note: {file}: interrupted while it was drawn: not written\n"


def test_a_drawing_in_time_is_written(tmp_path, capsys):
    file = tmp_path / "p.png"
    assert draw_within(file, half_then_sleep(file, 0.01), time.perf_counter(), 5)
    assert draw_within(file, half_then_sleep(file, 0.01), time.perf_counter(), None)
    assert file.read_text() == "half a picture" and capsys.readouterr().err == ""
