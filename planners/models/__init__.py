"""Learned planners. Each maps (maps (B,M,M), goals (B,2)) to (B,M,M) action distances."""

from __future__ import annotations

from planners.models.base import GridPlanner
from planners.models.gppn import GPPN
from planners.models.spt import SPT
from planners.models.vin import VIN

MODELS: dict[str, type[GridPlanner]] = {"spt": SPT, "vin": VIN, "gppn": GPPN}

__all__ = ["GPPN", "MODELS", "SPT", "VIN", "GridPlanner"]
