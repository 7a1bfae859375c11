"""Test configuration: off-screen rendering through EGL, set before mujoco is imported;
single-threaded BLAS; property tests with a fixed seed."""

import os

import symgrasp.sim  # noqa: F401  (sets MUJOCO_GL=egl, its one home, before anything imports mujoco)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest
from hypothesis import settings

# The helper modules' shared checks assert like the tests do: rewrite their asserts too.
pytest.register_assert_rewrite("tests.grasp_support", "tests.object_support")

# Property tests draw from a fixed seed (the same examples on every run and in CI); set
# SYMGRASP_HYPOTHESIS=explore to search with fresh random examples and the local database.
settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(
    "explore" if os.environ.get("SYMGRASP_HYPOTHESIS") == "explore" else "deterministic"
)
