"""Learned planners. Each maps (maps (B,M,M), goals (B,2)) to (B,M,M) action distances."""

from __future__ import annotations

from planners.models.base import GridPlanner
from planners.models.gppn import GPPN
from planners.models.spt import SPT
from planners.models.vin import VIN

#: The one registry of learned planners, in the order of the paper's tables; a new planner
#: is one file here and one entry. Its ``label`` names it in reports.
MODELS: dict[str, type[GridPlanner]] = {"vin": VIN, "gppn": GPPN, "spt": SPT}

__all__ = ["GPPN", "MODELS", "SPT", "VIN", "GridPlanner"]
