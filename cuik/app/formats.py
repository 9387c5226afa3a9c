"""What a file that is not a model file is: the one-line message for ``cuik solve x.urdf``.

A model file is TOML (or Minibex, by its ``.bch`` suffix). A file that fails to read
as TOML is often another format a user of cuik has at hand: an URDF robot, a pose
graph, a binary file. "TOML syntax error" then says nothing useful;
:func:`foreign_format` names the format and what to run instead.
"""

from __future__ import annotations

from pathlib import Path

#: the first words of a line of a 2-D or 3-D pose graph (g2o, TORO, GTSAM's text formats)
POSE_GRAPH_TAGS = ("VERTEX_SE2", "VERTEX_SE3", "VERTEX_XY", "VERTEX_TRACKXYZ", "VERTEX2", "VERTEX3",
                   "EDGE_SE2", "EDGE_SE3", "EDGE2", "EDGE3", "ODOMETRY", "LANDMARK2", "BR")

#: how much of the file is looked at
HEAD_BYTES = 4096


def foreign_format(path: str | Path, data: bytes) -> str | None:
    """The message for a file of another format than a model file, from its first bytes
    ``data`` (and its suffix); None when it looks like nothing known (a TOML error then).

    Examples
    --------
    >>> foreign_format("arm.urdf", b'<?xml version="1.0"?><robot name="arm">')  # doctest: +ELLIPSIS
    'an URDF robot description, not a model file: write a model of kind "urdf" that names it ...'
    >>> foreign_format("m.g2o", b"VERTEX_SE2 0 0 0 0\\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\\n")
    'a pose graph (g2o), not a model file: run it with cuik slam m.g2o'
    >>> foreign_format("m.g2o", bytes(range(256)))
    'a binary file, not a model file (a model file is TOML text, or Minibex with the suffix .bch)'
    >>> foreign_format("m.toml", b"x = = 1") is None
    True
    """
    path = Path(path)
    head = data[:HEAD_BYTES]
    if b"\x00" in head or _mostly_binary(head):
        return "a binary file, not a model file (a model file is TOML text, or Minibex with the suffix .bch)"
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff \t\r\n")
    if path.suffix.lower() in (".urdf", ".xacro") or text.startswith("<?xml") or "<robot" in text[:400]:
        return ('an URDF robot description, not a model file: write a model of kind "urdf" that names it '
                '(urdf = "' + path.name + '", with its [[closures]]; see docs/mechanisms.md)')
    words = [line.split(None, 1)[0] for line in text.splitlines() if line.strip() and not line.startswith("#")]
    if words and words[0].upper().startswith(POSE_GRAPH_TAGS):
        kind = "g2o" if "_" in words[0] else "TORO" if words[0].endswith(("2", "3")) else "pose graph text"
        return f"a pose graph ({kind}), not a model file: run it with cuik slam {path}"
    return None


def _mostly_binary(head: bytes) -> bool:
    """More than a tenth of the bytes are control characters other than whitespace."""
    if not head:
        return False
    control = sum(1 for b in head if b < 32 and b not in (9, 10, 12, 13))
    return control > len(head) / 10
