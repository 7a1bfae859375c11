"""Errors of the experiment layer."""

from symgrasp.sim.errors import SimError


class EvaluationError(SimError):
    """Bad evaluation settings or an unreadable results file."""
