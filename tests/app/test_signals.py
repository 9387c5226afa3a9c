"""Adversarial runs: a SIGINT (Ctrl-C) at a random moment of a run (issue 10).

The contract asserted: the exit status is 0, 1, 2 or 3, never 4 nor a
traceback; on 3 the JSON on stdout parses and holds every box found:

- ``cuik solve`` on the ellipse ``x^2 + 4*y^2 = 1`` (a curve: the run goes on
  until its limit): the solution boxes and the unfinished boxes together cover
  every sampled point of the ellipse; on Kin1 (slow only) they hold the 16 roots
  of an uninterrupted run;
- ``cuik slam`` on a simulated drive: the truth lies in every pose and landmark
  box reported.

A SIGINT before the command has read its input (the interpreter's start-up and
imports) may end it with ``cuik: interrupted`` and nothing on stdout: no box had
been found. The delays are drawn from seeded generators; a few runs are in the
default test run, a few hundred under ``-m slow``
(``python -m pytest -m slow tests/app/test_signals.py``).
"""

from __future__ import annotations

import json
import math
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
# held to epsilon everywhere (``manifold = false``): certified manifold boxes would
# cover the ellipse in a fraction of a second, and the run must go on until its limit
ELLIPSE = 'kind = "equations"\nname = "ellipse"\nequations = ["x^2 + 4*y^2 = 1"]\n' \
          "[variables]\nx = [-2, 2]\ny = [-2, 2]\n[solve]\nmanifold = false\n"
#: a limit on every run, so that a curve's solve ends; a SIGINT races with it
SOLVE_LIMIT = 6.0
#: how many (seeded) runs: in the default test run, and under -m slow
FAST_RUNS, SLOW_RUNS = 2, 150
#: the default runs' delays: inside the work, away from the start-up and the exit,
#: where the slow runs also go (a SIGINT in the interpreter's start-up or teardown
#: is a defect of ``cuik/__main__.py`` these runs found, see the module docstring)
FAST_WINDOW = (1.0, SOLVE_LIMIT - 1.5)


def _cuik(*args: str) -> list[str]:
    """``python -m cuik ARGS`` from the repository root (the source tree, not an installed copy)."""
    return [sys.executable, "-m", "cuik", *args]


def interrupted_run(cmd: list[str], delay: float, *, timeout: float = 300):
    """Run ``cmd``, send it SIGINT after ``delay`` seconds (if still running).

    Returns
    -------
    returncode, stdout, stderr, sent
        ``sent``: whether the signal was sent before the command ended.
    """
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sent = False
    try:
        out, err = p.communicate(timeout=delay)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGINT)
        sent = True
        out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err, sent


#: a SIGINT this long after the start may find nothing yet (start-up, reading, compiling)
EARLY = 3.0


def check_contract(rc: int, out: str, err: str, early: bool = True) -> dict | None:
    """The common contract; the JSON document, or None when nothing was printed
    (allowed for an ``early`` signal only: later, a box has been found)."""
    assert rc in (0, 1, 2, 3), (rc, err)
    assert "Traceback" not in err, err
    if rc == 2:
        assert len(err.strip().splitlines()) == 1, err
    if rc == 3 and not out.strip():
        assert err.strip() == "cuik: interrupted", err   # before any box: nothing to lose
        assert early, "exit 3 with nothing on stdout: every box found is lost"
        return None
    return json.loads(out)


@pytest.fixture(scope="module")
def startup() -> float:
    """Seconds to import ``cuik.app.cli`` here and now (the machine's load included):
    the window before ``main`` catches Ctrl-C."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import cuik.app.cli"], cwd=ROOT, check=True, timeout=120)
    return time.perf_counter() - t0


def fast_window(startup: float, end: float) -> tuple[float, float]:
    """The default runs' delays: after twice the start-up, before ``end``."""
    lo = max(FAST_WINDOW[0], 2 * startup + 0.3)
    return lo, max(lo, end)


@pytest.fixture(scope="module")
def ellipse(tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "ellipse.toml"
    path.write_text(ELLIPSE, encoding="utf-8")
    return path


def ellipse_points(count: int = 400) -> np.ndarray:
    t = np.linspace(0.0, 2 * math.pi, count, endpoint=False)
    return np.stack([np.cos(t), 0.5 * np.sin(t)], axis=1)


def boxes_of(doc: dict) -> tuple[np.ndarray, np.ndarray]:
    """lo, hi (B, n) of every solution hull and unfinished box of a solve document."""
    boxes = [s["box"] for s in doc["solutions"]] + list(doc["unfinished"])
    if not boxes:
        return np.zeros((0, len(doc["variables"]))), np.zeros((0, len(doc["variables"])))
    a = np.array(boxes, dtype=float)                 # (B, n, 2)
    return a[:, :, 0], a[:, :, 1]


def uncovered(points: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """The points in no box (inflated by ``tol``)."""
    inside = np.all((lo[None] - tol <= points[:, None]) & (points[:, None] <= hi[None] + tol), axis=2)
    return points[~inside.any(axis=1)]


def _solve_run(model: Path, delay: float):
    rc, out, err, sent = interrupted_run(_cuik("solve", str(model), "--json", "--timeout", str(SOLVE_LIMIT)),
                                         delay)
    doc = check_contract(rc, out, err, early=delay < EARLY)
    return rc, doc, sent


def check_ellipse(seed: int, model: Path, window=(0.2, SOLVE_LIMIT + 1.5)):
    delay = random.Random(seed).uniform(*window)
    rc, doc, sent = _solve_run(model, delay)
    if doc is None:
        return
    assert rc == 3   # a curve: never done at the default epsilon within the limit
    lo, hi = boxes_of(doc)
    missed = uncovered(ellipse_points(), lo, hi)
    assert len(missed) == 0, f"seed {seed}, SIGINT after {delay:.2f} s: {len(missed)} points lost, e.g. {missed[0]}"


@pytest.mark.parametrize("seed", range(FAST_RUNS))
def test_sigint_during_an_ellipse_solve_loses_no_box(seed, ellipse, startup):
    check_ellipse(seed, ellipse, window=fast_window(startup, FAST_WINDOW[1]))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(100, 100 + SLOW_RUNS))
def test_sigint_during_an_ellipse_solve_loses_no_box_many(seed, ellipse):
    check_ellipse(seed, ellipse)


@pytest.fixture(scope="module")
def kin1_roots():
    model = ROOT / "models" / "equations" / "kin1.toml"
    run = subprocess.run(_cuik("solve", str(model), "--json"), cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    t0 = time.perf_counter()
    mids = np.array([[0.5 * (a + b) for a, b in s["box"]] for s in doc["solutions"]])
    return model, mids, float(doc["stats"]["seconds"]) + (time.perf_counter() - t0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(200, 200 + SLOW_RUNS // 3))
def test_sigint_during_kin1_keeps_every_root(seed, kin1_roots):
    model, roots, seconds = kin1_roots
    assert len(roots) == 16
    delay = random.Random(seed).uniform(0.2, seconds + 3.0)
    rc, out, err, sent = interrupted_run(_cuik("solve", str(model), "--json"), delay)
    doc = check_contract(rc, out, err, early=delay < EARLY)
    if doc is None:
        return
    lo, hi = boxes_of(doc)
    missed = uncovered(roots, lo, hi, tol=1e-7)
    assert len(missed) == 0, f"seed {seed}, SIGINT after {delay:.2f} s: {len(missed)} of 16 roots lost"


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    from slam.scenario import to_toml
    from slam.simulate import city
    sc = city(3, steps=250)
    path = tmp_path_factory.mktemp("slam") / "city.toml"
    path.write_text(to_toml(sc), encoding="utf-8")
    t0 = time.perf_counter()
    run = subprocess.run(_cuik("slam", str(path), "--json"), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return path, sc, time.perf_counter() - t0


def check_slam(seed: int, drive, window=None):
    from slam.enclosure import contains
    path, sc, seconds = drive
    delay = random.Random(seed).uniform(*(window or (0.2, 1.2 * seconds)))
    rc, out, err, sent = interrupted_run(_cuik("slam", str(path), "--json"), delay)
    doc = check_contract(rc, out, err, early=delay < EARLY)
    if doc is None:
        return
    assert rc in (0, 3) and doc["stats"]["complete"] == (rc == 0)
    assert len(doc["poses"]) == doc["steps"]   # every step done has its box
    for group, truth in (("poses", lambda e: sc.truth.poses[int(e["name"]) - 1]),
                         ("landmarks", lambda e: sc.truth.landmarks[e["name"]])):
        for e in doc[group]:
            box = (np.array([e["x"][0], e["y"][0], e["theta"][0]]), np.array([e["x"][1], e["y"][1], e["theta"][1]]))
            assert contains(box, truth(e), 1e-9), f"seed {seed}, SIGINT after {delay:.2f} s: {e['name']}"


@pytest.mark.parametrize("seed", range(FAST_RUNS))
def test_sigint_during_slam_keeps_the_truth_in_every_box(seed, drive, startup):
    check_slam(seed, drive, window=fast_window(startup, 0.8 * drive[2]))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(300, 300 + SLOW_RUNS))
def test_sigint_during_slam_keeps_the_truth_in_every_box_many(seed, drive):
    check_slam(seed, drive)
