"""``cuik solve FILE --timeout T`` as a promise, measured on the big files of IBEX's suite.

The contract (``docs/cli.md``, ``--timeout``): the whole command (Python's start,
reading, compiling, solving, clustering and output) ends within
``T + max(1 s, 5 %)``; a longer limit never returns less. This script runs
``python -m cuik solve FILE --timeout T`` in a subprocess, as text, as ``--json``
or both (``--mode``), optionally with ``--workers N``, on the Minibex files of the
suite (``benchmarks/ibex-suite`` of the repository, or ``--suite DIR``) that have
at least ``--min-unknowns`` unknowns (80), filtered by ``--filter``, and prints one
row per file and mode:

- ``wall s``: the whole command, measured here (process start to exit);
- ``over s``: ``wall - T`` (negative: the command ended early);
- ``bound s``: ``T + max(1, 0.05 T)``, and ``ok`` whether ``wall`` kept to it;
- ``search s``: the seconds cuik reports (``stats.seconds``: the solve, its end
  included, not the reading nor the output);
- ``boxes``, ``left``, ``sols``: boxes processed, left unfinished, solution clusters;
- ``status``: ``solved``, ``infeasible``, ``limit (timeout)`` ... (``killed``: the
  process outlived the bound by ``--grace`` seconds).

and a summary: the worst overshoot (wall over the bound), and the worst undershoot
(``T - wall`` on a run the timeout stopped: time the promise gave that the command
did not use). It prints figures; it asserts nothing.

    python benchmarks/bench_limits.py                              # 10 s, text and --json
    python benchmarks/bench_limits.py --timeout 2 --filter BroydenTri
    python benchmarks/bench_limits.py --mode text --filter '*-1000*'
    python benchmarks/bench_limits.py --workers 2 --filter Yamamura1-0400
    python benchmarks/bench_limits.py --json-out limits.json      # the rows as JSON too

The machine's load (``os.getloadavg``) is printed before and after: on a shared
machine the search gets less CPU, not more time.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this repository's cuik, as in the subprocesses (run from ROOT)
sys.path.insert(0, str(ROOT / "benchmarks"))

from ibex_suite import DEFAULT_SUITE, print_columns, suite_files  # noqa: E402

#: the text report's last line: ``2 solution clusters, 0 certified, 3110 unfinished;
#: status limit (timeout); 3110 boxes processed, 3109 bisections, 4.93 s``
SUMMARY = re.compile(r"(\d+) solution clusters?, (\d+) certified, (\d+) unfinished; status (.+?); "
                     r"(\d+) box(?:es)? processed, (\d+) bisections?, ([0-9.e+-]+) s\s*$")
EXIT_STATUS = {0: "solved", 1: "infeasible", 2: "refused", 3: "limit", 4: "error"}


def bound(timeout: float) -> float:
    """The promise: ``T + max(1 s, 5 %)``.

    >>> bound(10.0), bound(100.0)
    (11.0, 105.0)
    """
    return timeout + max(1.0, 0.05 * timeout)


def big_files(suite: Path, pattern: str | None, min_unknowns: int) -> list[tuple[str, int]]:
    """``(path relative to the suite, unknowns)`` of the files with at least ``min_unknowns``
    unknowns, as the reader finds them (refused files left out)."""
    from cuik.app.minibex import load
    from cuik.core.errors import CuikInputError

    out = []
    for rel in suite_files(suite, pattern):
        try:
            n = len(load(suite / rel).store.variables)
        except CuikInputError:
            continue
        if n >= min_unknowns:
            out.append((rel, n))
    return out


def run(path: Path, timeout: float, mode: str, workers: int | None, grace: float) -> dict:
    """One ``cuik solve`` in a subprocess, as ``mode`` (``text`` or ``json``): its figures."""
    cmd = [sys.executable, "-m", "cuik", "solve", str(path), "--timeout", str(timeout)]
    if mode == "json":
        cmd.append("--json")
    if workers:
        cmd += ["--workers", str(workers)]
    t = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=bound(timeout) + grace, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall_s": round(time.perf_counter() - t, 3)}
    wall = time.perf_counter() - t
    out = {"status": EXIT_STATUS.get(proc.returncode, f"exit {proc.returncode}"), "wall_s": round(wall, 3),
           "stdout_bytes": len(proc.stdout)}
    if proc.returncode not in (0, 1, 3):
        out["message"] = " ".join(proc.stderr.strip().splitlines()[-1:])
        return out
    if mode == "json":
        try:
            doc = json.loads(proc.stdout)
        except json.JSONDecodeError:
            return {**out, "status": "error", "message": "no JSON on stdout"}
        out.update(status=doc["status"] + (f" ({doc['stopped_by']})" if doc.get("stopped_by") else ""),
                   search_s=doc["stats"]["seconds"], boxes=doc["stats"]["boxes_processed"],
                   left=len(doc["unfinished"]), solutions=len(doc["solutions"]))
    else:
        last = proc.stdout.strip().splitlines()[-1:] or [""]
        m = SUMMARY.search(last[0])
        if m is None:
            return {**out, "status": "error", "message": "no summary line"}
        out.update(status=m.group(4), search_s=float(m.group(7)), boxes=int(m.group(5)),
                   left=int(m.group(3)), solutions=int(m.group(1)))
    return out


HEADER = ["file", "n", "mode", "wall s", "over s", "bound s", "ok", "search s", "boxes", "left", "sols", "status"]


def cells(row: dict) -> list[str]:
    r = row["run"]

    def f(v, fmt="{:.2f}"):
        return "-" if v is None else fmt.format(v)

    return [row["file"], str(row["unknowns"]), row["mode"], f(r.get("wall_s")), f(row["over_s"], "{:+.2f}"),
            f(row["bound_s"]), "yes" if row["ok"] else "NO", f(r.get("search_s"), "{:.3g}"),
            f(r.get("boxes"), "{}"), f(r.get("left"), "{}"), f(r.get("solutions"), "{}"),
            r["status"] + (f" [{r['message']}]" if r.get("message") else "")]


def print_table(rows: list[dict]) -> None:
    print_columns(HEADER, [cells(r) for r in rows])


def summary(rows: list[dict]) -> dict:
    """The worst overshoot (wall over the bound, of every run) and the worst undershoot
    (``T - wall`` of the runs the timeout stopped)."""
    over = max(rows, key=lambda r: r["run"]["wall_s"] - r["bound_s"], default=None)
    stopped = [r for r in rows if "timeout" in r["run"]["status"] or r["run"]["status"] == "limit"]
    under = max(stopped, key=lambda r: -r["over_s"], default=None)
    return {
        "runs": len(rows),
        "within_bound": sum(r["ok"] for r in rows),
        "stopped_by_timeout": len(stopped),
        "worst_overshoot": None if over is None else
        {"file": over["file"], "mode": over["mode"], "over_bound_s": round(over["run"]["wall_s"] - over["bound_s"], 3),
         "over_s": over["over_s"]},
        "worst_undershoot": None if under is None else
        {"file": under["file"], "mode": under["mode"], "under_s": round(-under["over_s"], 3)},
    }


def load_text() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--timeout", "--limit", type=float, default=10.0, metavar="T",
                        help="cuik's --timeout per run (10)")
    parser.add_argument("--mode", choices=("text", "json", "both"), default="both",
                        help="the report cuik writes: text, --json, or both, one run each (both)")
    parser.add_argument("--workers", type=int, default=None, metavar="N", help="cuik's --workers N (default: serial)")
    parser.add_argument("--filter", metavar="PATTERN", help="only the files whose path holds PATTERN (or glob)")
    parser.add_argument("--min-unknowns", type=int, default=80, metavar="N", help="only files of N unknowns or more")
    parser.add_argument("--suite", metavar="DIR", default=str(DEFAULT_SUITE),
                        help="the suite folder (default: benchmarks/ibex-suite, shipped)")
    parser.add_argument("--grace", type=float, default=10.0, metavar="S",
                        help="kill a run this long past its bound (10)")
    parser.add_argument("--json-out", metavar="OUT", help="also write the rows and the summary to OUT")
    args = parser.parse_args(argv)
    suite = Path(args.suite)
    if not suite.is_dir():
        print(f"bench_limits: no suite folder {suite}", file=sys.stderr)
        return 2
    files = big_files(suite, args.filter, args.min_unknowns)
    modes = ["text", "json"] if args.mode == "both" else [args.mode]
    print(f"{len(files)} files of {args.min_unknowns}+ unknowns, --timeout {args.timeout:g}, "
          f"bound {bound(args.timeout):g} s, modes {', '.join(modes)}"
          + (f", --workers {args.workers}" if args.workers else "") + f"; {load_text()}", flush=True)
    rows = []
    for rel, n in files:
        for mode in modes:
            r = run(suite / rel, args.timeout, mode, args.workers, args.grace)
            row = {"file": rel, "unknowns": n, "mode": mode, "run": r, "bound_s": bound(args.timeout),
                   "over_s": round(r["wall_s"] - args.timeout, 3), "ok": r["wall_s"] <= bound(args.timeout)}
            rows.append(row)
            print("  ".join(cells(row)), flush=True)
    print()
    print_table(rows)
    s = summary(rows)
    print()
    print(f"{s['runs']} runs, {s['within_bound']} within the bound, {s['stopped_by_timeout']} stopped by the timeout")
    if s["worst_overshoot"]:
        w = s["worst_overshoot"]
        print(f"worst overshoot: {w['file']} ({w['mode']}) wall - T = {w['over_s']:+.2f} s, "
              f"{w['over_bound_s']:+.2f} s over the bound")
    if s["worst_undershoot"]:
        w = s["worst_undershoot"]
        if w["under_s"] > 0:
            print(f"worst undershoot (stopped by the timeout): {w['file']} ({w['mode']}) "
                  f"ended {w['under_s']:.2f} s before T")
        else:
            print(f"no undershoot: every run the timeout stopped ended at T or after it (the earliest: "
                  f"{w['file']} ({w['mode']}), {-w['under_s']:.2f} s after T)")
    print(load_text())
    if args.json_out:
        Path(args.json_out).write_text(json.dumps({"timeout": args.timeout, "workers": args.workers,
                                                   "rows": rows, "summary": s}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
