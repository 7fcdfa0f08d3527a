"""What a planning domain is: its maps, whether they wrap around, and its extra arrays."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from planners.datasets import DatasetSpec


class DatasetError(ValueError):
    """A dataset file or request that cannot be used; the message names the file."""


class Domain:
    """One kind of planning dataset. Subclasses set ``name`` and ``torus`` and write
    :meth:`maps`; the rest has defaults. ``planners.datasets`` does the shared work: chunks
    and seeds, redrawing maps with no free cell, goals, exact distances, files."""

    name: str = ""
    torus: bool = False  # both axes wrap around

    def check(self, spec: DatasetSpec) -> None:
        """Refuse settings this domain cannot generate (DatasetError)."""

    def prepare(self, spec: DatasetSpec) -> object:
        """Anything loaded once per dataset and shared by every chunk (e.g. source maps)."""
        return None

    def maps(self, spec: DatasetSpec, rng: np.random.Generator, n: int,
             context: object) -> dict[str, np.ndarray]:
        """``maps`` uint8 (n, M, M), 1 = obstacle, plus any per-map arrays drawn with them
        (redrawn together when a map has no free cell)."""
        raise NotImplementedError

    def finish(self, spec: DatasetSpec, out: dict[str, np.ndarray]) -> None:
        """Add arrays derived from the final maps (e.g. the arm's workspace images)."""

    def meta(self, spec: DatasetSpec) -> dict:
        """What a dataset's meta records of this domain beyond the spec."""
        return {}
