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
