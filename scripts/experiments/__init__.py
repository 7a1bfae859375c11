"""Experiments over the robot: episodes, scoring, evaluations, videos, benchmarks."""
