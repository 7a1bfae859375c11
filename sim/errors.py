"""Errors the simulation raises on purpose (bad object names, unreadable meshes, ...)."""

from symgrasp.planner.errors import SymgraspError


class SimError(SymgraspError):
    """Bad input to, or a failure of, the simulated world (objects, scenes, rendering)."""
