"""--plot on an equations model draws the boxes (png and svg)."""

import pytest

from cuik.app.cli import main
from tests.helpers import MODELS

pytest.importorskip("matplotlib")


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_plot_an_equations_model(tmp_path, capsys, suffix):
    out = tmp_path / f"boxes{suffix}"
    code = main(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--plot", str(out)])
    assert code == 0 and out.exists() and out.stat().st_size > 1000
    assert "plot written" in capsys.readouterr().out


def test_plot_needs_png_or_svg(tmp_path, capsys):
    code = main(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--plot", str(tmp_path / "x.jpg")])
    assert code == 2 and "png or .svg" in capsys.readouterr().err


def test_the_plot_keeps_to_the_timeout(tmp_path, capsys, monkeypatch):
    # --timeout bounds the whole command, the picture drawn after the output too: a
    # drawing that outlasts it is stopped, the file it began removed, and the exit
    # status is the limit's (the solutions were written before)
    import dataclasses
    import time

    import cuik.app.loading as loading

    def slow_plot(result, file):
        with open(file, "w") as f:
            f.write("half a picture")
        time.sleep(30)

    real = loading.load_model
    monkeypatch.setattr(loading, "load_model",
                        lambda *a, **k: dataclasses.replace(real(*a, **k), plot=slow_plot))
    out = tmp_path / "boxes.png"
    t = time.perf_counter()
    code = main(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--plot", str(out),
                 "--timeout", "1"])
    elapsed = time.perf_counter() - t
    captured = capsys.readouterr()
    assert code == 3 and elapsed < 2.5 and not out.exists()
    assert "2 solution clusters" in captured.out and "not written" in captured.err
