"""Helpers shared by the tests: paths, box checks, hypothesis strategies, mechanism references."""

from .paths import MODELS, ROOT, in_some_box

__all__ = ["MODELS", "ROOT", "in_some_box"]
