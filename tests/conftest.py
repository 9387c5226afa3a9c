"""Test configuration: the hypothesis profiles."""

import os

from hypothesis import settings

# Property tests explore new random cases on every local run; under CI (CI=true)
# they replay a fixed sequence, so that a landing never depends on the draw.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
