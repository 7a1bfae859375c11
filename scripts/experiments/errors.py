"""Errors of the experiment layer."""

from sim.errors import SimError


class EvaluationError(SimError):
    """Bad evaluation settings or an unreadable results file."""
