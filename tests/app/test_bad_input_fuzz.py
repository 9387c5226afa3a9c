"""Fuzz the loaders and the command line with malformed input.

The standard: bad input ends with exit status 2 and exactly one line on stderr
naming the file (and the field where known); never a traceback, never exit 4
(an internal error). A variant that happens to still be a valid model may solve
(0), prove no solution (1) or hit the box limit (3).

Every shipped model under ``models/`` is mutated by a seeded generator: fields
deleted, renamed, duplicated or set to a wrong type (string, list, table, bool,
negative, NaN, inf, huge, empty list, nested list), equation strings broken,
and the URDF files of the robots truncated, emptied, replaced by non-XML or
other XML, or edited (a joint naming a missing link, a bad attribute, ...).
Set ``CUIK_FUZZ_N`` to run more variants per model than the default.
"""

from __future__ import annotations

import copy
import io
import json
import logging
import math
import os
import random
import re
import shutil
import tomllib
import warnings
import xml.etree.ElementTree as ET
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from cuik.app.cli import main
from tests.helpers import MODELS

N = int(os.environ.get("CUIK_FUZZ_N", "30"))

# -- a tiny TOML writer (inline tables only, enough for any parsed document) ----------


def _key(k) -> str:
    return json.dumps(str(k), ensure_ascii=False)


def _val(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(doc: dict) -> str:
    return "".join(f"{_key(k)} = {_val(v)}\n" for k, v in doc.items())


# -- mutations of a parsed model ---------------------------------------------------

BAD_VALUES = [
    "garbage", "", [], [[1.0, 2.0], [3.0]], [[]], {}, {"x": 1}, True, False, -1, -1e300, 0, 0.0,
    float("nan"), float("inf"), float("-inf"), 1e308, 10**30, -(10**30), [float("nan"), 1.0],
    [1.0, float("inf")], [float("-inf"), float("inf")], [3.0, 1.0], [1.0, 2.0, 3.0, 4.0], ["a", "b"],
    [True, False], [1.0], [{"a": 1}], "x^2", 2**63, [2**70, 2**71],
]

BAD_EQUATIONS = [
    "", "=", "x = ", "= y", "1.2.3 * x = 0", "x^^2 = 1", "2e = x", "x ** = 1", "((x + 1) = 0",
    "x + 1) = 0", "__import__('os')", "x.real = 1", "foo(x) = 1", "x = y = 1", "sin() = 0",
    "sin(x, x) = 0", "1e999 * x = 1", "x / 0 = 1", "nan * x = 0", "inf = x", "lambda: 1",
    "x; y", "'x' = 1", "x @ x = 1", "x ^ 1e400 = 1", "x ^ 10000000000 = 1", "exp(exp(exp(x))) = 1",
    "log(-1) = x", "sqrt(-4) = x", "x ^ (-1) = 0", "1/x = 0", "0 = 1", "x_undefined = 1", "pi = 3",
    "x != 1", "x < 1", "x == 1", "x = 1 # c", "\u00e9 = 1", "x = 1\ny = 2",
]


def paths(node, prefix=()):
    """Every (path, value) in a parsed document, the root excluded."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,), v
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,), v
            yield from paths(v, prefix + (i,))


def _parent(doc, path):
    node = doc
    for p in path[:-1]:
        node = node[p]
    return node


def mutate(doc: dict, rng: random.Random) -> tuple[dict, str]:
    """One malformed variant of ``doc`` and a description of the change."""
    doc = copy.deepcopy(doc)
    all_paths = list(paths(doc))
    path, value = rng.choice(all_paths)
    parent = _parent(doc, path)
    key = path[-1]
    ops = ["delete", "bad", "bad", "bad", "rename", "unknown", "duplicate"]
    if isinstance(value, str) and ("=" in value or re.search(r"[a-z]\^|\d", value)):
        ops += ["equation"] * 4
    if isinstance(value, str):
        ops += ["name"]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        ops += ["scale"]
    op = rng.choice(ops)
    where = "/".join(map(str, path))
    if op == "delete":
        del parent[key]
    elif op == "bad":
        parent[key] = copy.deepcopy(rng.choice(BAD_VALUES))
    elif op == "rename":
        if isinstance(parent, dict):
            parent[str(key) + "x"] = parent.pop(key)
        else:
            parent[key] = {"renamed": value}
    elif op == "unknown":
        target = value if isinstance(value, dict) else parent if isinstance(parent, dict) else doc
        target["colour"] = "red"
    elif op == "duplicate":
        if isinstance(parent, list):
            parent.append(copy.deepcopy(value))
        else:
            parent[key] = [value, value]
    elif op == "equation":
        if rng.random() < 0.5:
            parent[key] = rng.choice(BAD_EQUATIONS)
        else:  # break a number or an operator inside the string
            s = value
            i = rng.randrange(len(s) + 1)
            parent[key] = s[:i] + rng.choice([".", "..", "e", "^", "*", "(", ")", "=", "1e", "#", "$", " x"]) + s[i:]
    elif op == "name":
        parent[key] = rng.choice(["", " ", "pi", "ground", "1x", "a b", "x", "base_link", "tool", "O2",
                                  "door1", "L1", "no_such", "\u00e9", "sin", "__import__"])
    elif op == "scale":
        parent[key] = value * rng.choice([-1, 1e300, -1e300, 0, 1e-300, float("nan"), float("inf")])
    return doc, f"{op} {where}"


# -- mutations of an URDF file -------------------------------------------------------

def urdf_variants(text: str, rng: random.Random, n: int) -> list[tuple[str, str]]:
    fixed = [
        ("empty", ""),
        ("not xml", "this is not XML {"),
        ("truncated", text[: len(text) // 2]),
        ("wrong xml", "<?xml version='1.0'?><foo><bar/></foo>"),
        ("no links", "<robot name='r'></robot>"),
        ("no name", "<robot><link name='a'/></robot>"),
        ("binary", "\x00\x01\x02"),
        ("utf16", None),
    ]
    out = [(d, t) for d, t in fixed if t is not None]
    root = ET.fromstring(text)
    for _ in range(n):
        r = copy.deepcopy(root)
        js = r.findall("joint")
        ls = r.findall("link")
        j = rng.choice(js)
        op = rng.choice(["parent", "child", "drop_link", "attr", "type", "dup_link", "dup_joint",
                         "cycle", "mimic", "limit", "axis", "origin", "drop_elem"])
        if op in ("parent", "child"):
            j.find(op).set("link", "no_such_link")
        elif op == "drop_link":
            r.remove(rng.choice(ls))
        elif op == "attr":
            el = rng.choice([e for e in j.iter() if e.attrib])
            a = rng.choice(list(el.attrib))
            el.set(a, rng.choice(["", "x", "nan", "inf", "1 2", "1e999 0 0", "-"]))
        elif op == "type":
            j.set("type", rng.choice(["floating", "planar", "spherical", "", "REVOLUTE"]))
        elif op == "dup_link":
            r.append(copy.deepcopy(rng.choice(ls)))
        elif op == "dup_joint":
            r.append(copy.deepcopy(j))
        elif op == "cycle":
            c = copy.deepcopy(j)
            c.set("name", "cycle_joint")
            c.find("parent").set("link", j.find("child").get("link"))
            c.find("child").set("link", js[0].find("parent").get("link"))
            r.append(c)
        elif op == "mimic":
            ET.SubElement(j, "mimic", joint=js[0].get("name"))
        elif op == "limit":
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", effort="1", velocity="1")
            lim.set("lower", rng.choice(["3", "x", "nan", "-inf", "1e999"]))
            lim.set("upper", rng.choice(["-3", "y", "nan", "inf", ""]))
        elif op == "axis":
            ax = j.find("axis")
            if ax is None:
                ax = ET.SubElement(j, "axis")
            ax.set("xyz", rng.choice(["0 0 0", "1 0", "a b c", "nan 0 1", "inf 0 0", "1e-320 0 0"]))
        elif op == "origin":
            o = j.find("origin")
            if o is None:
                o = ET.SubElement(j, "origin")
            o.set(rng.choice(["xyz", "rpy"]),
                  rng.choice(["1 2", "nan nan nan", "inf 0 0", "x y z", "1e308 1e308 1e308"]))
        elif op == "drop_elem":
            sub = list(j)
            if sub:
                j.remove(rng.choice(sub))
        out.append((f"urdf {op} {j.get('name')}", ET.tostring(r, encoding="unicode")))
    return out


# -- running the command line ------------------------------------------------------

class _Lines(logging.Handler):
    """Log records (yourdfpy logs its errors) go to stderr in the console script."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.lines: list[str] = []

    def emit(self, record):
        self.lines.append(record.getMessage())


def run(argv: list[str]) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    log = _Lines()
    logging.getLogger().addHandler(log)
    try:
        with redirect_stderr(err), redirect_stdout(out), warnings.catch_warnings(record=True) as warned:
            warnings.simplefilter("always")
            rc = main(argv)
    finally:
        logging.getLogger().removeHandler(log)
    # the console script prints warnings and log records on stderr: they count as lines
    return rc, err.getvalue() + "".join(line + "\n" for line in log.lines + [str(w.message) for w in warned])


def check(argv: list[str], file: str | None, what: str) -> int:
    rc, err = run(argv)
    ctx = f"{what}: cuik {' '.join(argv)} -> {rc}: {err!r}"
    assert rc in (0, 1, 2, 3), ctx
    assert "Traceback" not in err, ctx
    if rc == 2:
        lines = err.splitlines()
        assert len(lines) == 1, ctx
        if file is not None:
            assert file in lines[0], ctx
    return rc


def commands(kind: str, path: str) -> list[list[str]]:
    if kind == "slam":
        return [["slam", path, "--steps", "2"]]
    return [["solve", path, "--max-boxes", "50"], ["equations", path]]


SHIPPED = sorted(p for p in MODELS.rglob("*.toml"))


def _copy_models(tmp_path: Path) -> Path:
    dst = tmp_path / "models"
    shutil.copytree(MODELS, dst)
    return dst


@pytest.mark.parametrize("model", SHIPPED, ids=lambda p: str(p.relative_to(MODELS)))
def test_malformed_toml(model, tmp_path):
    """Random malformed variants of every shipped model: exit 0-3, never 4; 2 is one line."""
    base = tomllib.loads(model.read_text())
    kind = base["kind"]
    rng = random.Random(f"{model.name}-{N}")
    dst = _copy_models(tmp_path) / model.relative_to(MODELS)
    n = N if kind != "slam" else max(1, N // 2)
    for i in range(n):
        doc, what = mutate(base, rng)
        dst.write_text(dumps(doc))
        for argv in commands(kind if doc.get("kind") != "slam" else "slam", str(dst))[:1 + (i % 2)]:
            check(argv, str(dst), what)


def test_toml_syntax_and_files(tmp_path):
    """Not TOML at all, an empty file, a directory, a missing file, a wrong kind."""
    cases = {
        "syntax.toml": "kind = \n",
        "empty.toml": "",
        "nokind.toml": 'name = "x"\n',
        "badkind.toml": 'kind = "spaceship"\n',
        "kindlist.toml": 'kind = ["equations"]\n',
        "kindtable.toml": '[kind]\na = 1\n',
        "binary.toml": "\x00\x01",
        "dupkey.toml": 'kind = "equations"\nkind = "linkage"\n',
    }
    for name, text in cases.items():
        p = tmp_path / name
        p.write_text(text)
        for cmd in ("solve", "compare", "equations", "slam"):
            assert check([cmd, str(p)], str(p), name) == 2
    (tmp_path / "latin1.toml").write_bytes(b'kind = "\xe9"\n')
    (tmp_path / "dir.toml").mkdir()
    for name in ("latin1.toml", "dir.toml", "missing.toml"):
        p = str(tmp_path / name)
        for cmd in ("solve", "compare", "equations", "slam"):
            assert check([cmd, p], p, name) == 2


ROBOTS = sorted((MODELS / "robots").glob("*.toml"))


@pytest.mark.parametrize("model", ROBOTS, ids=lambda p: p.name)
def test_malformed_urdf(model, tmp_path):
    """The URDF a robot model points at: missing, empty, not XML, other XML, edited."""
    dst = _copy_models(tmp_path) / "robots" / model.name
    urdf = dst.parent / tomllib.loads(model.read_text())["urdf"]
    rng = random.Random(f"{model.name}-urdf-{N}")
    for what, text in urdf_variants(urdf.read_text(), rng, N):
        urdf.write_text(text)
        check(["solve", str(dst), "--max-boxes", "50"], str(dst), what)
    urdf.write_bytes("<robot name='r'/>".encode("utf-16"))
    check(["equations", str(dst)], str(dst), "utf-16")
    urdf.unlink()
    assert check(["solve", str(dst)], str(dst), "missing urdf") == 2
    urdf.mkdir()
    assert check(["solve", str(dst)], str(dst), "urdf is a directory") == 2
    for target in ("", ".", "..", "/", "no/such/dir.urdf", "x" * 300, "bad\x00name"):
        doc = tomllib.loads(model.read_text())
        doc["urdf"] = target
        dst.write_text(dumps(doc))
        assert check(["equations", str(dst)], str(dst), f"urdf = {target!r}") == 2


# -- flag fuzz --------------------------------------------------------------------

HUGE = "99999999999999999999999"
GARBAGE = ["", "x", "-1", "0", "nan", "inf", "-inf", "1e999", "1.5", HUGE, "--json",
           "0x10", "1_000", " 3", "\u00e9"]
FLAGS = {
    "solve": ["--epsilon", "--max-boxes", "--timeout", "--shave", "--plot"],
    "compare": ["--epsilon", "--max-boxes", "--timeout", "--shave"],
    "equations": [],
    "slam": ["--epsilon", "--max-boxes", "--timeout", "--shave", "--steps", "--plot", "--drop", "--only",
             "--closure-gap"],
    "simulate": ["--seed", "--out"],
}
SWITCHES = {
    "solve": ["--json", "--no-bisect"],
    "compare": ["--json", "--no-bisect"],
    "equations": ["--json"],
    "slam": ["--json", "--no-bisect", "--no-landmarks", "--no-reduction", "--no-closure"],
    "simulate": [],
}


def _model_for(cmd: str) -> str:
    if cmd == "slam":
        return str(MODELS / "slam/lobby.toml")
    if cmd == "simulate":
        return "lobby"
    return str(MODELS / "equations/circle-parabola.toml")


def test_flag_fuzz(tmp_path, monkeypatch):
    """Garbage values for every flag of every command: exit 2 (or a run that works), never 4."""
    monkeypatch.chdir(tmp_path)  # --out and --plot garbage lands here
    for cmd, flags in FLAGS.items():
        target = _model_for(cmd)
        limit = ["--steps", "2"] if cmd == "slam" else ["--max-boxes", "20"] if cmd in ("solve", "compare") else []
        for flag in flags:
            for value in GARBAGE:
                if flag == "--shave" and value == HUGE:
                    continue  # test_shave_huge
                argv = [cmd, target, flag, value] + ([] if flag in ("--steps", "--max-boxes") else limit)
                if cmd == "slam" and flag == "--steps":
                    argv = [cmd, target, flag, value, "--timeout", "5"]
                check(argv, None, " ".join(argv))
            check([cmd, target, flag], None, f"{flag} without a value")
        for sw in SWITCHES[cmd]:
            check([cmd, target, sw, "extra-arg"] + limit, None, f"{sw} extra")
        check([cmd, target, "--no-such-flag"], None, "unknown flag")
        check([cmd], None, "no model")
        check([cmd, target, target], None, "two models")
    for argv in ([], ["frobnicate"], ["--json"], ["solve", "--epsilon"], ["simulate", "no-such-preset"],
                 ["simulate", ""], ["slam", _model_for("slam"), "--closure-gap", "3", "--steps", "1"],
                 ["slam", _model_for("slam"), "--drop", "1:no_such", "--steps", "2"],
                 ["slam", _model_for("slam"), "--only", "no_such", "--steps", "2"],
                 ["simulate", "lobby", "--out", str(tmp_path / "no/such/dir/x.toml")],
                 ["simulate", "lobby", "--out", str(tmp_path)],
                 ["solve", str(MODELS / "equations/circle-parabola.toml"), "--plot", str(tmp_path / "x.png")],
                 ["solve", str(MODELS / "linkages/four-bar.toml"), "--plot", str(tmp_path / "no/such/x.png"),
                  "--max-boxes", "20"],
                 ["slam", _model_for("slam"), "--plot", str(tmp_path / "no/such/x.png"), "--steps", "2"],
                 ["solve", _model_for("slam")], ["compare", _model_for("slam")]):
        check(list(argv), None, " ".join(argv))


def test_shave_huge():
    check(["solve", _model_for("solve"), "--shave", HUGE, "--max-boxes", "20"], None, "--shave huge")


def test_equations_plot_missing_dir(tmp_path):
    check(["solve", _model_for("solve"), "--plot", str(tmp_path / "no/such/x.png")], None, "plot dir")
