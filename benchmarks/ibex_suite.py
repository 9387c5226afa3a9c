"""cuik on IBEX's own solver benchmark suite, beside ibexsolve's reference figures.

Runs ``python -m cuik solve FILE --json --timeout S`` in a subprocess on every
Minibex file of the suite (``benchmarks/ibex-suite`` of the
repository, or ``--suite DIR``), and prints one row per file: its unknowns, how
cuik ended (status, solution clusters, certified ones, boxes, seconds) and what
``ibexsolve`` reported with a 10 s limit (``ibexsolve-reference.json`` in the
suite folder; a ``solved`` entry without a count is read as 0: ibexsolve proved
the file infeasible); then a summary: files solved by both with equal counts, files
where the counts differ (each one a defect to explain: fewer clusters than
ibexsolve's solutions when cuik finished is the worst), files only cuik solved,
files only ibexsolve solved, and the geometric mean of the time ratio
cuik / ibexsolve on the files both solved. ibexsolve's reference seconds are what it
reported, its solve alone; the summary ends with the start floor measured in the same
run (a Python process that only imports numpy) and the whole-command ratio a command
costing only that would have: no numpy-based Python command can go below it.

    python benchmarks/ibex_suite.py                          # every file, 10 s each
    python benchmarks/ibex_suite.py --limit 30 --filter Bratu
    python benchmarks/ibex_suite.py --json suite.json         # the same as a JSON document
    python benchmarks/ibex_suite.py --ibex-under 2            # the files ibexsolve solved in under 2 s

cuik's time is given twice: ``solve s`` is the solve alone (``stats.seconds``),
``wall s`` the whole command (Python start, reading, compiling, solving), ``cpu s`` the
CPU seconds the command took (the machine may be shared: wall time is not CPU time). The
process is killed if it outlives the limit by more than ``--grace`` seconds
(``killed``: it did not stop at its limit, a defect too). Exit codes of
``cuik solve``: 0 solved, 1 proved infeasible, 2 refused (bad or unsupported
input), 3 stopped by the limit, 4 internal error.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this repository's cuik, as in the subprocesses (run from ROOT)
#: the suite, shipped with the repository (IBEX's files, LGPL-3.0: benchmarks/ibex-suite/README.md)
DEFAULT_SUITE = ROOT / "benchmarks" / "ibex-suite"
REFERENCE = "ibexsolve-reference.json"

#: cuik's exit codes, by name in the table
EXIT_STATUS = {0: "solved", 1: "infeasible", 2: "refused", 3: "limit", 4: "error"}
#: the cuik statuses that mean "every box was processed"
FINISHED = ("solved", "infeasible")


def suite_files(suite: Path, pattern: str | None) -> list[str]:
    """The ``.bch`` files of the suite, as paths relative to it (sorted), filtered by ``pattern``
    (a substring, or a glob when it holds ``*?[``; case-insensitive)."""
    files = sorted(p.relative_to(suite).as_posix() for p in suite.rglob("*.bch"))
    if not pattern:
        return files
    pat = pattern.lower()
    if any(c in pat for c in "*?["):
        return [f for f in files if fnmatch.fnmatch(f.lower(), pat) or fnmatch.fnmatch(Path(f).name.lower(), pat)]
    return [f for f in files if pat in f.lower()]


def unknowns(path: Path) -> int | None:
    """The number of unknowns the reader finds (None if it refuses the file)."""
    from cuik.app.minibex import load
    from cuik.core.errors import CuikInputError

    try:
        return len(load(path).store.variables)
    except CuikInputError:
        return None


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_cuik(path: Path, limit: float, grace: float, epsilon: float | None, lp: str | None = None) -> dict:
    """One ``cuik solve`` in a subprocess: its status, counts, times (``cpu_s``: the
    subprocess's CPU seconds, user and system) and message."""
    cmd = [sys.executable, "-m", "cuik", "solve", str(path), "--json", "--timeout", str(limit)]
    if epsilon is not None:
        cmd += ["--epsilon", str(epsilon)]
    if lp is not None:
        cmd += ["--lp", lp]
    t, cpu = time.perf_counter(), _children_cpu()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=limit + grace, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall_s": round(time.perf_counter() - t, 3),
                "message": f"still running {limit + grace:g} s after the start (limit {limit:g} s)"}
    out = {"status": EXIT_STATUS.get(proc.returncode, f"exit {proc.returncode}"),
           "wall_s": round(time.perf_counter() - t, 3), "cpu_s": round(_children_cpu() - cpu, 3)}
    if proc.returncode in (0, 1, 3):
        try:
            doc = json.loads(proc.stdout)
        except json.JSONDecodeError:
            return {**out, "status": "error", "message": "no JSON on stdout"}
        sols = doc["solutions"]
        out.update(solutions=len(sols), certified=sum(s["certified"] for s in sols),
                   unfinished=len(doc["unfinished"]), boxes=doc["stats"]["boxes_processed"],
                   solve_s=doc["stats"]["seconds"], stopped_by=doc.get("stopped_by"))
    else:
        out["message"] = " ".join(proc.stderr.strip().splitlines()[-1:])
    return out


def ibex_count(ibex: dict | None) -> int | None:
    """ibexsolve's solution count where it solved the file. A ``solved`` entry without a
    count is a run that proved the file infeasible (ibexsolve prints no count then): 0."""
    if ibex is None or ibex.get("status") != "solved":
        return None
    return 0 if ibex.get("solutions") is None else ibex["solutions"]


def verdict(cuik: dict, ibex: dict | None) -> str:
    """How cuik's answer compares with ibexsolve's (see the module docstring)."""
    c_done = cuik["status"] in FINISHED
    i_done = ibex_count(ibex) is not None
    if c_done and i_done:
        c, i = cuik["solutions"], ibex_count(ibex)
        return "equal" if c == i else ("FEWER" if c < i else "more")
    if c_done:
        return "cuik only"
    if i_done:
        return "ibex only"
    return "neither"


def geometric_mean(values: list[float]) -> float | None:
    values = [v for v in values if v > 0 and math.isfinite(v)]
    if not values:
        return None
    return math.exp(sum(math.log(v) for v in values) / len(values))


def start_floor(repeats: int = 5) -> dict:
    """The least wall seconds of a Python process that only starts, and of one that only
    imports numpy (best of ``repeats`` each, measured now, on this machine's load): what
    any whole command of a numpy-based Python tool costs before it reads a file."""
    def best(code: str) -> float:
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True)
            times.append(time.perf_counter() - t)
        return min(times)

    return {"python_s": best("pass"), "numpy_s": best("import numpy")}


def summarize(rows: list[dict], floor: dict | None = None) -> dict:
    """The counts of the summary, and the time ratios on the files both solved.

    With ``floor`` (:func:`start_floor`), also the whole-command ratio a command would
    have that took only the start of a Python process importing numpy:
    ``exp(mean(log(numpy_s / ibex cpu_s)))`` over the same files, the least ratio any
    numpy-based Python command can reach against ibexsolve's reported times (which
    count its solve, not its process start or its parsing).
    """
    by = {}
    for r in rows:
        by.setdefault(r["verdict"], []).append(r["file"])
    both = [r for r in rows if r["verdict"] in ("equal", "FEWER", "more")]
    solve_ratio = geometric_mean([r["cuik"]["solve_s"] / r["ibex"]["cpu_s"] for r in both if r["ibex"].get("cpu_s")])
    wall_ratio = geometric_mean([r["cuik"]["wall_s"] / r["ibex"]["cpu_s"] for r in both if r["ibex"].get("cpu_s")])
    cpu_ratio = geometric_mean([r["cuik"]["cpu_s"] / r["ibex"]["cpu_s"] for r in both
                                if r["ibex"].get("cpu_s") and r["cuik"].get("cpu_s")])
    ibex_geomean = geometric_mean([r["ibex"]["cpu_s"] for r in both if r["ibex"].get("cpu_s")])
    floor_ratio = None
    if floor and ibex_geomean:
        floor_ratio = floor["numpy_s"] / ibex_geomean
    statuses = {}
    for r in rows:
        statuses[r["cuik"]["status"]] = statuses.get(r["cuik"]["status"], 0) + 1
    return {
        "files": len(rows),
        "read": sum(r["unknowns"] is not None for r in rows),
        "refused": sum(r["unknowns"] is None for r in rows),
        "cuik_status": statuses,
        "both_solved": len(both),
        "equal_counts": len(by.get("equal", [])),
        "fewer_than_ibex": by.get("FEWER", []),
        "more_than_ibex": by.get("more", []),
        "only_cuik": by.get("cuik only", []),
        "only_ibex": by.get("ibex only", []),
        "neither": len(by.get("neither", [])),
        "geomean_time_ratio_solve": solve_ratio,
        "geomean_time_ratio_wall": wall_ratio,
        "geomean_time_ratio_cpu": cpu_ratio,
        "ibex_geomean_cpu_s": ibex_geomean,
        "start_floor": floor,
        "geomean_time_ratio_floor": floor_ratio,
        "cpu_s": round(sum(r["cuik"].get("cpu_s") or 0.0 for r in rows), 3),
        "wall_s": round(sum(r["cuik"].get("wall_s") or 0.0 for r in rows), 3),
    }


HEADER = ["file", "n", "cuik", "sols", "cert", "boxes", "solve s", "wall s", "cpu s", "ibexsolve", "sols", "cells",
          "s", "verdict"]


def _fmt(v, digits=3):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def row_cells(r: dict) -> list[str]:
    c, i = r["cuik"], r["ibex"] or {}
    status = c["status"] + (f" ({c['unfinished']} left)" if c.get("unfinished") else "")
    return [r["file"], _fmt(r["unknowns"]), status, _fmt(c.get("solutions")), _fmt(c.get("certified")),
            _fmt(c.get("boxes")), _fmt(c.get("solve_s")), _fmt(c.get("wall_s")), _fmt(c.get("cpu_s")),
            i.get("status", "-"),
            _fmt(ibex_count(r["ibex"])), _fmt(i.get("cells")), _fmt(i.get("cpu_s")), r["verdict"]]


def print_columns(header: list[str], cells: list[list[str]]) -> None:
    """A table of text cells, each column as wide as its widest cell, under a rule."""
    widths = [max(len(x) for x in col) for col in zip(header, *cells)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip())
    print("  ".join("-" * w for w in widths))
    for c in cells:
        print("  ".join(x.ljust(w) for x, w in zip(c, widths)).rstrip())


def print_table(rows: list[dict]) -> None:
    print_columns(HEADER, [row_cells(r) for r in rows])


def print_summary(s: dict, limit: float) -> None:
    def names(files):
        return (": " + ", ".join(files)) if files else ""

    print()
    print(f"{s['files']} files, {s['read']} read, {s['refused']} refused; cuik ({limit:g} s per file): "
          + ", ".join(f"{v} {k}" for k, v in sorted(s["cuik_status"].items())))
    print(f"solved by both: {s['both_solved']}, equal counts {s['equal_counts']}, "
          f"differing {len(s['fewer_than_ibex']) + len(s['more_than_ibex'])}")
    print(f"  cuik fewer than ibexsolve (the worst: explain each): {len(s['fewer_than_ibex'])}"
          f"{names(s['fewer_than_ibex'])}")
    print(f"  cuik more than ibexsolve: {len(s['more_than_ibex'])}{names(s['more_than_ibex'])}")
    print(f"only cuik solved: {len(s['only_cuik'])}{names(s['only_cuik'])}")
    print(f"only ibexsolve solved: {len(s['only_ibex'])}{names(s['only_ibex'])}")
    print(f"neither: {s['neither']}")
    for key, what in (("geomean_time_ratio_solve", "solve"), ("geomean_time_ratio_wall", "whole command"),
                      ("geomean_time_ratio_cpu", "whole command's CPU")):
        v = s[key]
        print(f"geometric mean of the time ratio cuik / ibexsolve ({what}) on the files both solved: "
              + ("-" if v is None else f"{v:.3g}"))
    if s.get("ibex_geomean_cpu_s"):
        print(f"geometric mean of ibexsolve's reported seconds on those files: {s['ibex_geomean_cpu_s']:.3g} s "
              "(its solve: not its process start or its parsing)")
    if s.get("start_floor"):
        f = s["start_floor"]
        print(f"start floor here, best of 5: python -c pass {f['python_s']:.3f} s, python -c 'import numpy' "
              f"{f['numpy_s']:.3f} s; a command taking only the latter would have a whole-command ratio of "
              f"{s['geomean_time_ratio_floor']:.3g}")
    print(f"cuik's commands: {s['wall_s']:.1f} s wall, {s['cpu_s']:.1f} s CPU in all")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--limit", type=float, default=10.0, metavar="S", help="cuik's --timeout per file (10)")
    parser.add_argument("--filter", metavar="PATTERN", help="only the files whose path holds PATTERN (or glob)")
    parser.add_argument("--json", metavar="OUT", help="also write the rows and the summary to OUT")
    parser.add_argument("--suite", metavar="DIR", default=str(DEFAULT_SUITE),
                        help="the suite folder (default: benchmarks/ibex-suite, shipped)")
    parser.add_argument("--grace", type=float, default=None, metavar="S",
                        help="kill a run this long after its limit (default: max(10, limit))")
    parser.add_argument("--epsilon", type=float, default=None, help="cuik's --epsilon (default: cuik's own)")
    parser.add_argument("--lp", choices=("auto", "on", "off"), default=None, help="cuik's --lp (default: cuik's own)")
    parser.add_argument("--ibex-under", type=float, default=None, metavar="S",
                        help="only the files ibexsolve solved in under S seconds (its reference cpu_s)")
    args = parser.parse_args(argv)
    suite = Path(args.suite)
    if not suite.is_dir():
        print(f"ibex_suite: no suite folder {suite}", file=sys.stderr)
        return 2
    ref_path = suite / REFERENCE
    reference = json.loads(ref_path.read_text())["files"] if ref_path.exists() else {}
    grace = args.grace if args.grace is not None else max(10.0, args.limit)
    files = suite_files(suite, args.filter)
    if args.ibex_under is not None:
        files = [f for f in files if ibex_count(reference.get(f)) is not None
                 and (reference[f].get("cpu_s") or 0.0) < args.ibex_under]
    rows = []
    print(f"{len(files)} files from {args.suite}, limit {args.limit:g} s per file", flush=True)
    for rel in files:
        path = suite / rel
        cuik = run_cuik(path, args.limit, grace, args.epsilon, args.lp)
        ibex = reference.get(rel)
        row = {"file": rel, "unknowns": unknowns(path), "cuik": cuik, "ibex": ibex, "ibex_solutions": ibex_count(ibex),
               "verdict": verdict(cuik, ibex)}
        rows.append(row)
        print("  ".join(row_cells(row)) + (f"  [{cuik['message']}]" if cuik.get("message") else ""), flush=True)
    print()
    print_table(rows)
    summary = summarize(rows, start_floor())
    print_summary(summary, args.limit)
    if args.json:
        doc = {"suite": args.suite, "limit": args.limit, "epsilon": args.epsilon, "lp": args.lp,
               "ibex_under": args.ibex_under, "rows": rows, "summary": summary}
        Path(args.json).write_text(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
