"""Mapping learned through a frozen planner (see docs/ARCHITECTURE.md)."""

# before anything here imports torch: how long its OpenMP threads spin (planners/openmp.py)
import planners  # noqa: F401
