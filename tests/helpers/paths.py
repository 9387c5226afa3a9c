"""The repository's folders, and a point-in-boxes check on JSON boxes."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "models"


def in_some_box(point, boxes, tol=0.0) -> bool:
    """True when ``point`` lies in one of the boxes ``[[lo, hi], ...]`` (JSON form)."""
    for box in boxes:
        if all(lo - tol <= p <= hi + tol for p, (lo, hi) in zip(point, box)):
            return True
    return False
