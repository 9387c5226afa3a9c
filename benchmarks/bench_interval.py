"""Per-call cost of cuik.core.interval's operations (compiled) against their numpy
reference (tests/helpers/reference_interval.py), on batches of 1, 8, 100 and 10,000
intervals. Prints a table of microseconds per call.

    python benchmarks/bench_interval.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cuik.core import interval as iv  # noqa: E402
from tests.helpers import reference_interval as ref  # noqa: E402

SIZES = (1, 8, 100, 10_000)
OPS = {  # name: (arguments from four random arrays a <= b, c <= d)
    "add": lambda a, b, c, d: (a, b, c, d), "mul": lambda a, b, c, d: (a, b, c, d),
    "div": lambda a, b, c, d: (a, b, c, d), "sqr": lambda a, b, c, d: (a, b),
    "pow_int": lambda a, b, c, d: (a, b, 3), "sqrt": lambda a, b, c, d: (a, b),
    "exp": lambda a, b, c, d: (a, b), "sin": lambda a, b, c, d: (a, b), "tan": lambda a, b, c, d: (a, b),
    "bwd_mul": lambda a, b, c, d: (a, b, c, d, a, b), "bwd_cos": lambda a, b, c, d: (c * 0.1, d * 0.1, a, b),
    "bwd_tan": lambda a, b, c, d: (c, d, a, b),
}


def per_call(fn, args, repeat):
    t = timeit.Timer(lambda: fn(*args))
    n, _ = t.autorange()
    return min(t.repeat(repeat, n)) / n * 1e6


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"{'op':10s}" + "".join(f"{f'n={n} numpy/compiled µs':>28s}" for n in SIZES))
    for name, make in OPS.items():
        row = f"{name:10s}"
        for n in SIZES:
            x, y = np.sort(rng.uniform(-3, 3, (2, n)), axis=0), np.sort(rng.uniform(-3, 3, (2, n)), axis=0)
            a = make(x[0], x[1], y[0], y[1])
            with iv.quiet():
                t_ref = per_call(getattr(ref, name), a, args.repeat)
            t_new = per_call(getattr(iv, name), a, args.repeat)
            row += f"{t_ref:>14.2f} /{t_new:>10.2f}  "
        print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
