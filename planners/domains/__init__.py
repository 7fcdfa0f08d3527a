"""The planning domains, one module each; a new domain is one file and one line here."""

from __future__ import annotations

from planners.domains.base import DatasetError, Domain
from planners.domains.manip import Manipulation
from planners.domains.nav import Navigation
from planners.domains.real import RealWorld

DOMAINS: dict[str, Domain] = {d.name: d for d in (Navigation(), Manipulation(), RealWorld())}

__all__ = ["DOMAINS", "DatasetError", "Domain"]
