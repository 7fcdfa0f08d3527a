"""How views are taken: one dataclass that every caller takes its defaults from
(``e2e.render_dataset``, ``renderers.sheet``, ``renderers.benchmark``)."""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass, fields

SHADINGS = ("diffuse", "pbr")
#: The four view directions (x, y) in the order callers list a cell's views: -y, +y, -x, +x.
#: ``e2e`` maps the planners' actions onto them (``e2e.views.VIEW_DIRECTIONS``).
COMPASS: tuple[tuple[float, float], ...] = ((0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0))


@dataclass(frozen=True)
class ViewSettings:
    """Camera, image and shading of a view."""

    image_size: int = 128  # pixels per side (square images)
    hfov: float = 90.0  # field of view, degrees (horizontal = vertical)
    camera_height: float = 1.25  # metres above the floor
    pitch: float = -30.0  # degrees, negative looks down (see e2e.visibility)
    cluster: float = 0.02  # merge mesh vertices closer than this (metres; 0 keeps all)
    msaa: int = 0  # multisamples per pixel (0: one sample; pyrender's own is 4)
    shading: str = "diffuse"  # diffuse (fast on software GL) or pbr (pyrender's)
    ambient: float = 0.45  # ambient light strength (grey)
    light: float = 1.6  # headlight strength: a directional light along the view

    HELP = {
        "image_size": "view side in pixels",
        "hfov": "field of view in degrees",
        "camera_height": "camera height, metres above the floor",
        "pitch": "camera tilt in degrees, negative looks down (a level 90-degree camera at "
                 "1.25 m misses low obstacles in the cell in front: e2e.visibility)",
        "cluster": "merge mesh vertices closer than this many metres (0 = keep all)",
        "msaa": "multisamples per pixel (0 = one sample; pyrender's own is 4)",
        "shading": "diffuse (fast on software GL) or pyrender's pbr",
        "ambient": "ambient light strength",
        "light": "headlight strength (a directional light along the view)",
    }

    @classmethod
    def add_arguments(cls, ap: argparse.ArgumentParser, only: tuple[str, ...] | None = None
                      ) -> None:
        """Flags --image-size, --hfov, ... with this dataclass's defaults."""
        for f in fields(cls):
            if only is not None and f.name not in only:
                continue
            extra = {"choices": SHADINGS} if f.name == "shading" else {}
            ap.add_argument("--" + f.name.replace("_", "-"), type=type(f.default),
                            default=f.default, help=f"{cls.HELP[f.name]} ({f.default})",
                            **extra)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> ViewSettings:
        """The settings given on a command line (defaults for flags it did not add)."""
        return cls(**{f.name: getattr(args, f.name) for f in fields(cls)
                      if hasattr(args, f.name)})

    def renderer_options(self) -> dict:
        """Keyword arguments of :class:`renderers.offscreen.ViewRenderer`."""
        return {"image_size": self.image_size, "hfov": self.hfov, "cluster": self.cluster,
                "msaa": self.msaa, "shading": self.shading, "ambient": self.ambient,
                "light": self.light}

    def record(self) -> dict:
        return asdict(self)
