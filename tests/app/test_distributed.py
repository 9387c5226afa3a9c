"""Branch-and-prune on a Dask cluster (issue 12): the same clusters as the serial run,
nothing lost when a worker dies, limits kept.

One local cluster of two worker processes is shared by the module (it takes a few
seconds to start). Its scheduler gives up a task at the first worker it loses
(``allowed-failures`` 0), so that the driver's own resubmission is what a killed
worker exercises. The runs force the work through the workers: the initial box is
the first task and each task stops after a few boxes, handing the rest back.
``-m slow`` adds every shipped model and the command line on a timeout.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from cuik.app.cli import main
from cuik.app.loading import load_model
from cuik.core.result import Status
from cuik.core.solver import Solver
from cuik.core.store import ConstraintStore
from tests.helpers import MODELS, ROOT

distributed = pytest.importorskip("distributed")

from cuik.core.distributed import DistributedOptions, DistributedSolver  # noqa: E402

#: every task a few boxes, the initial box the first task: the machinery, not the speed
FORCED = DistributedOptions(pieces_per_worker=0.5, task_boxes=16, task_seconds=None)
#: the initial box the first task, short tasks: for every shipped model (some have 10⁵ boxes)
THROUGH_WORKERS = DistributedOptions(pieces_per_worker=0.5, task_seconds=0.5)

#: the shipped models cuik solve reads (the SLAM scenarios are cuik slam's)
SHIPPED = sorted(p for kind in ("equations", "linkages", "robots", "minibex") for p in (MODELS / kind).iterdir()
                 if p.suffix in (".toml", ".bch"))
#: those of the default run: systems of the IBEX set, a curve, mechanisms, no solution
QUICK = ["equations/cyclohexane.toml", "equations/kin1.toml", "linkages/3rpr.toml", "linkages/four-bar-curve.toml",
         "robots/puma560-ik.toml", "equations/two-circles-apart.toml", "minibex/circle-parabola.bch"]


@pytest.fixture(scope="module")
def client():
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
                                           memory_limit="2GiB")
    c = distributed.Client(cluster, set_as_default=False)
    yield c
    c.close()
    cluster.close()


def grid_store(n: int) -> ConstraintStore:
    """``x_i² + 0.1·x_{i+1} = 1/4`` (cyclic) in ``[-1, 1]ⁿ``: 2ⁿ regular roots, near ``(±1/2, …)``."""
    store = ConstraintStore()
    for i in range(n):
        store.add_variable(f"x{i}", -1, 1)
    for i in range(n):
        store.add_equation(f"x{i}^2 + 0.1*x{(i + 1) % n} = 0.25")
    return store


def grid_roots(n: int) -> np.ndarray:
    """The 2ⁿ roots of :func:`grid_store`, by Newton's method from every sign pattern."""
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * n, indexing="ij")).reshape(n, -1).T
    x = 0.5 * signs
    for _ in range(30):
        f = x**2 + 0.1 * np.roll(x, -1, axis=1) - 0.25
        jac = np.zeros((len(x), n, n))
        jac[:, np.arange(n), np.arange(n)] = 2 * x
        jac[:, np.arange(n), (np.arange(n) + 1) % n] += 0.1
        x = x - np.linalg.solve(jac, f[..., None])[..., 0]
    assert np.abs(x**2 + 0.1 * np.roll(x, -1, axis=1) - 0.25).max() < 1e-12
    assert len(np.unique(np.round(x, 6), axis=0)) == 2**n
    return x


def in_box(points, lo, hi) -> np.ndarray:
    return np.all((lo <= points) & (points <= hi), axis=1)


def covered(points, result) -> np.ndarray:
    """Which points lie in a solution cluster or an unfinished box of ``result``."""
    hit = np.zeros(len(points), dtype=bool)
    for c in result.solutions:
        hit |= in_box(points, c.lo, c.hi)
    for lo, hi in result.unfinished:
        hit |= in_box(points, lo, hi)
    return hit


def assert_same_clusters(serial, dist, store):
    """The same count; each serial cluster's point (its certified solution, or its
    hull's centre) lies in exactly one distributed cluster, a different one each."""
    periodic = tuple(j for j, v in enumerate(store.variables) if v.periodic)
    assert dist.status is serial.status
    assert len(dist.solutions) == len(serial.solutions)
    matched = set()
    for c in serial.solutions:
        point = 0.5 * (c.lo + c.hi)
        hits = [k for k, d in enumerate(dist.solutions) if d.contains(point, periodic)]
        assert len(hits) == 1, (point, hits)
        matched.add(hits[0])
    assert len(matched) == len(serial.solutions)
    assert sum(c.certified for c in dist.solutions) == sum(c.certified for c in serial.solutions)


def check_model(path, client, split=FORCED):
    store = load_model(str(path), solvable=True).store
    serial = Solver(store).solve()
    solver = DistributedSolver(store, client=client, distributed=split)
    dist = solver.solve()
    assert_same_clusters(serial, dist, store)
    assert dist.stats["workers"] == 2 and dist.stats["resubmitted"] == 0
    assert dist.stats["tasks"] >= 1 and len(solver.task_log) == dist.stats["tasks"]
    assert dist.stats["boxes_processed"] == sum(e["boxes_processed"] for e in solver.task_log)
    assert dist.unfinished == []


@pytest.mark.parametrize("model", QUICK)
def test_same_clusters_as_serial(model, client):
    check_model(MODELS / model, client)


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_every_shipped_model_same_clusters(path, client):
    check_model(path, client, THROUGH_WORKERS)


def test_default_split_and_time_budget(client):
    """The default options: the driver splits, the tasks run on a time budget."""
    store = load_model(str(MODELS / "equations" / "kin1.toml"), solvable=True).store
    dist = DistributedSolver(store, client=client).solve()
    assert_same_clusters(Solver(store).solve(), dist, store)


def test_killed_worker_loses_nothing(client):
    """SIGKILL to a worker process while it runs a task: its boxes are handed out again."""
    n = 9
    store, roots = grid_store(n), grid_roots(n)
    pids = client.run(os.getpid)  # worker address -> process id
    state = {"kills": 0, "lost": False}

    def on_task(entry):
        if entry["lost"]:
            state["lost"] = True
        if state["lost"] or state["kills"] >= 3 or entry["id"] < 2:
            return
        # a worker other than the one that just handed its boxes back, in the middle of a task
        for address, keys in client.processing().items():
            if address != entry["worker"] and address in pids and any(str(k).startswith("cuik-task") for k in keys):
                os.kill(pids.pop(address), signal.SIGKILL)
                state["kills"] += 1
                return

    solver = DistributedSolver(store, client=client, on_task=on_task,
                               distributed=DistributedOptions(task_seconds=0.3))
    result = solver.solve()
    assert state["kills"] >= 1, "no worker was running a task"
    assert state["lost"] and result.stats["resubmitted"] >= 1
    assert result.status is Status.SOLVED and result.unfinished == []
    assert len(result.solutions) == 2**n and all(c.certified for c in result.solutions)
    assert covered(roots, result).all()
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_timeout_reports_unfinished(client):
    """A timeout on the cluster: back in time, every root in a solution or unfinished box."""
    # 13 unknowns, 8,192 roots: about 9 s of serial solving on an idle machine, so that
    # 1.5 s stops it on two workers (10 unknowns took 1.2 s serial, and an idle CI
    # machine's two workers solved them all within the limit)
    n = 13
    store, roots = grid_store(n), grid_roots(n)
    limit = 1.5
    t = time.perf_counter()
    result = DistributedSolver(store, client=client, timeout=limit).solve()
    elapsed = time.perf_counter() - t
    assert elapsed < limit + 3.0
    assert result.status is Status.TIME_LIMIT and result.unfinished
    assert covered(roots, result).all()


def test_box_limit_is_global(client):
    store = grid_store(6)
    result = DistributedSolver(store, client=client, max_boxes=40,
                               distributed=DistributedOptions(task_boxes=8, task_seconds=None)).solve()
    assert result.status is Status.BOX_LIMIT and result.unfinished
    assert result.stats["boxes_processed"] <= 40
    assert covered(grid_roots(6), result).all()


def test_interrupt_reports_unfinished(client):
    """Ctrl-C in the driver: the tasks are cancelled and their boxes reported."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals need the main thread")
    n = 9
    store, roots = grid_store(n), grid_roots(n)

    def on_task(entry):
        if entry["id"] == 3:
            os.kill(os.getpid(), signal.SIGINT)

    result = DistributedSolver(store, client=client, on_task=on_task,
                               distributed=DistributedOptions(task_boxes=16, task_seconds=None)).solve()
    assert result.status is Status.INTERRUPTED and result.stats["interrupted"]
    assert result.unfinished
    assert covered(roots, result).all()


# -- the command line --------------------------------------------------------------

def test_missing_dask_is_one_line(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    code = main(["solve", str(MODELS / "equations" / "kin1.toml"), "--workers", "2"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "pip install 'cuik[distributed]'" in err and "--workers" in err


def test_workers_and_scheduler_together_refused(capsys):
    code = main(["solve", str(MODELS / "equations" / "kin1.toml"), "--workers", "2", "--scheduler", "tcp://x:1"])
    assert code == 2 and "not both" in capsys.readouterr().err


@pytest.mark.parametrize("flag", [["--workers", "0"], ["--workers", "two"]])
def test_bad_workers_flag(flag, capsys):
    code = main(["solve", str(MODELS / "equations" / "kin1.toml"), *flag])
    assert code == 2 and capsys.readouterr().err.count("\n") == 1


def test_serial_path_does_not_import_dask():
    code = ("import sys; from cuik.app.cli import main; main(['solve', 'models/equations/circle-parabola.toml', "
            "'--json']); print([m for m in ('dask', 'distributed') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_cli_scheduler_flag(client, capsys):
    """``--scheduler ADDRESS``: the JSON gains the workers and tasks."""
    code = main(["solve", str(MODELS / "equations" / "cyclohexane.toml"), "--json",
                 "--scheduler", client.scheduler.address])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and len(doc["solutions"]) == 16
    assert doc["stats"]["workers"] == 2 and doc["stats"]["tasks"] >= 0


@pytest.mark.parametrize("address", ["garbage", "tcp://127.0.0.1:port", "foo://127.0.0.1:1", " "])
def test_cli_bad_scheduler_address(address, capsys):
    code = main(["solve", str(MODELS / "equations" / "kin1.toml"), "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--scheduler" in err


def test_cli_unreachable_scheduler(capsys):
    code = main(["solve", str(MODELS / "equations" / "kin1.toml"), "--scheduler", "tcp://127.0.0.1:9",
                 "--timeout", "2"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "scheduler" in err


def write_grid(path, n) -> str:
    eqs = ", ".join(f'"x{i}^2 + 0.1*x{(i + 1) % n} = 0.25"' for i in range(n))
    variables = "\n".join(f"x{i} = [-1, 1]" for i in range(n))
    path.write_text(f'kind = "equations"\nname = "grid{n}"\nequations = [{eqs}]\n[variables]\n{variables}\n')
    return str(path)


@pytest.mark.slow
def test_cli_timeout_with_workers(tmp_path):
    """``cuik solve --workers 2 --timeout T`` ends within T plus a few seconds (the
    cluster's start counts), exit 3, with every root in a solution or unfinished box."""
    # 14 unknowns, 16,384 roots: about 18 s of serial solving on an idle machine, 9 s or
    # more on two workers; 12 unknowns took two workers 3.4 s, within the old 10 s limit
    n, limit = 14, 6.0
    model = write_grid(tmp_path / "grid.toml", n)
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "cuik", "solve", model, "--workers", "2", "--timeout", str(limit),
                        "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    elapsed = time.perf_counter() - t
    assert p.returncode == 3, p.stderr
    doc = json.loads(p.stdout)
    assert doc["status"] == "limit" and doc["stopped_by"] == "timeout" and doc["unfinished"]
    assert doc["stats"]["workers"] == 2
    assert elapsed < limit + 5.0, elapsed
    lo = np.array([[a for a, _ in b] for b in [s["box"] for s in doc["solutions"]] + doc["unfinished"]])
    hi = np.array([[b_ for _, b_ in b] for b in [s["box"] for s in doc["solutions"]] + doc["unfinished"]])
    roots = grid_roots(n)
    assert all(in_box(roots[k:k + 1], lo, hi).any() for k in range(len(roots)))


def test_the_driver_leaves_time_for_the_report_it_will_write():
    # 3,000 pooled boxes of 1,000 unknowns, written as JSON (2 numbers an unknown, 1.5 µs
    # each: 9 s): the tasks get 0.9 T less (the cap); counted only, as text, nearly nothing
    from cuik.core.distributed import COLLECT_GRACE, FINISH_RESERVE, _Drive
    from cuik.core.solver import JSON_REPORT, REPORT_RESERVE_CAP, TEXT_REPORT

    n, boxes, limit = 1000, 3000, 10.0
    store = ConstraintStore()
    for i in range(n):
        store.add_variable(f"x{i}", -1, 1)
    store.add_equation("x0 = 0")
    left = {}
    for name, report in (("json", JSON_REPORT), ("text", TEXT_REPORT)):
        solver = DistributedSolver(store, workers=1, timeout=limit, report=report)   # no cluster is started
        drive = _Drive(solver, None, None)
        drive.pool.take(drive.pool.count)
        drive.pool.put(np.full((boxes, n), -1.0), np.full((boxes, n), 1.0), None)
        left[name] = drive._tasks_left() - drive._time_left() + COLLECT_GRACE + FINISH_RESERVE
    assert left["json"] == pytest.approx(-REPORT_RESERVE_CAP * limit, abs=1e-3)   # the clock moves meanwhile
    assert -0.1 < left["text"] < 0   # 10 µs a box for the grouping only
