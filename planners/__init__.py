"""Exact and learned planners on occupancy grids (see docs/ARCHITECTURE.md)."""

# before anything here imports torch: how long its OpenMP threads spin (planners/openmp.py)
from planners import openmp  # noqa: F401
