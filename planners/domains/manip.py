"""Manipulation (paper Appendix B): the configuration space of a 2-link planar arm among
0-5 circles in the unit workspace; both axes (the two joint angles) wrap around.

Appendix B calls theta1 and theta2 "the orientation of two links", which reads two ways:
theta2 relative to link 1 (the joint angle, our default) or link 2's own orientation in the
workspace ("absolute"). The two configuration spaces of one workspace are a shear of each
other (:func:`shear_theta2`), not a symmetry of the grid: a planner trained on one reading
need not plan on the other (README, "Other generators' conventions")."""

from __future__ import annotations

import numpy as np

from planners.domains.base import DatasetError, Domain

# 2-link arm of Appendix B, in the unit workspace
ARM_BASE = (0.5, 0.5)
ARM_LINK = 0.25
#: what theta2 (the columns) measures: link 2's angle from link 1, or from the workspace's x axis
ARM_ANGLES = ("relative", "absolute")


def arm_joints(m: int, angles: str = "relative") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base, elbow and tip positions (m,m,2) of the arm for cell (i, j):
    theta1 = 2*pi*i/m, theta2 = 2*pi*j/m relative to link 1 (or, ``angles="absolute"``, link
    2's orientation in the workspace)."""
    if angles not in ARM_ANGLES:
        raise ValueError(f"unknown arm angles {angles!r} (expected one of {ARM_ANGLES})")
    t = 2 * np.pi * np.arange(m) / m
    t1, t2 = np.meshgrid(t, t, indexing="ij")
    base = np.broadcast_to(np.array(ARM_BASE), (m, m, 2))
    elbow = base + ARM_LINK * np.stack([np.cos(t1), np.sin(t1)], -1)
    a2 = t1 + t2 if angles == "relative" else t2
    tip = elbow + ARM_LINK * np.stack([np.cos(a2), np.sin(a2)], -1)
    return base, elbow, tip


def shear_theta2(a: np.ndarray, goals: np.ndarray | None = None):
    """A relative-angle configuration space (..., m, m) (or any array over its cells) as the
    absolute-angle one of the same workspace: cell (i, j) of the result is cell (i, j - i mod
    m). With ``goals`` (n, 2) as (i, j), also returns them moved along, (i, j + i mod m)."""
    m = a.shape[-1]
    idx = (np.arange(m)[None, :] - np.arange(m)[:, None]) % m
    out = np.take_along_axis(a, np.broadcast_to(idx, a.shape), -1)
    if goals is None:
        return out
    return out, np.stack([goals[:, 0], (goals[:, 1] + goals[:, 0]) % m], 1)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p (...,2) to segments a-b (...,2), broadcast."""
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def random_circles(rng: np.random.Generator, n: int, lo: int, hi: int) -> np.ndarray:
    """(n, max(hi,1), 3) circles (cx, cy, r); rows past each map's count are NaN."""
    k = max(hi, 1)
    count = rng.integers(lo, hi + 1, n)
    dist = rng.uniform(0.25, 0.75, (n, k))
    angle = rng.uniform(0.0, 2 * np.pi, (n, k))
    radius = 0.05 + rng.random((n, k)) * (dist - 0.15 - 0.05)
    c = np.stack([ARM_BASE[0] + dist * np.cos(angle), ARM_BASE[1] + dist * np.sin(angle),
                  radius], -1).astype(np.float32)
    c[np.arange(k)[None] >= count[:, None]] = np.nan
    return c


def configuration_space(circles: np.ndarray, m: int, angles: str = "relative") -> np.ndarray:
    """(n,m,m) uint8: 1 where a link comes within a circle (centre-to-segment <= r)."""
    base, elbow, tip = arm_joints(m, angles)
    hit = np.zeros((len(circles), m, m), bool)
    for c in circles.astype(np.float64).transpose(1, 0, 2)[:, :, None, None, :]:  # (n,1,1,3)
        centre, r = c[..., :2], c[..., 2]
        d = np.minimum(_segment_distance(centre, base, elbow),
                       _segment_distance(centre, elbow, tip))
        hit |= d <= r  # NaN rows compare False
    return hit.astype(np.uint8)


RASTER_RULES = ("centre", "corner", "touch", "inside")


def workspace_image(circles: np.ndarray, p: int, rule: str = "centre") -> np.ndarray:
    """(n,p,p) uint8: pixel (row, col), the square x in [col/p, (col+1)/p), y in [row/p,
    (row+1)/p), is 1 where ``rule`` says it is in a circle: "centre" (the datasets' rule:
    its centre, x=(col+.5)/p, y=(row+.5)/p, is inside), "corner" (its corner x=col/p,
    y=row/p is: the image half a pixel off), "touch" (any of its square is: circles grow by
    up to a pixel's diagonal), "inside" (all of it is: they shrink). The last three are
    other generators' conventions, for ``experiments/arm_raster_probe.py``."""
    if rule not in RASTER_RULES:
        raise ValueError(f"unknown raster rule {rule!r} (expected one of {RASTER_RULES})")
    lo = np.arange(p) / p
    hi, mid = lo + 1 / p, lo + 0.5 / p
    inside = np.zeros((len(circles), p, p), bool)
    for c in circles.astype(np.float64).transpose(1, 0, 2)[:, :, None, None, :]:
        cx, cy = c[..., 0], c[..., 1]
        if rule in ("centre", "corner"):
            xs = mid if rule == "centre" else lo
            dx, dy = xs[None, None, :] - cx, xs[None, :, None] - cy
        elif rule == "touch":  # the square's point nearest the centre
            dx = np.clip(cx, lo[None, None, :], hi[None, None, :]) - cx
            dy = np.clip(cy, lo[None, :, None], hi[None, :, None]) - cy
        else:  # "inside": its farthest corner
            dx = np.maximum(abs(lo[None, None, :] - cx), abs(hi[None, None, :] - cx))
            dy = np.maximum(abs(lo[None, :, None] - cy), abs(hi[None, :, None] - cy))
        inside |= dx * dx + dy * dy <= c[..., 2] ** 2
    return inside.astype(np.uint8)


def rotate_circles(circles: np.ndarray, k: int, m: int) -> np.ndarray:
    """The workspace turned by 2*pi*k/m about the arm's base: its configuration space is the
    original's with theta1 shifted by k cells (rows rolled by k)."""
    a = 2 * np.pi * k / m
    c = circles.astype(np.float64).copy()
    x, y = c[..., 0] - ARM_BASE[0], c[..., 1] - ARM_BASE[1]
    c[..., 0] = ARM_BASE[0] + np.cos(a) * x - np.sin(a) * y
    c[..., 1] = ARM_BASE[1] + np.sin(a) * x + np.cos(a) * y
    return c


def mirror_circles(circles: np.ndarray) -> np.ndarray:
    """The workspace mirrored in the horizontal line through the base (y -> 1 - y, the
    workspace image's rows reversed): (theta1, theta2) -> (-theta1, -theta2)."""
    c = circles.astype(np.float64).copy()
    c[..., 1] = 2 * ARM_BASE[1] - c[..., 1]
    return c


class Manipulation(Domain):
    name = "manip"
    torus = True

    def check(self, spec):
        if spec.arm_angles not in ARM_ANGLES:
            raise DatasetError(f"unknown arm angles '{spec.arm_angles}' (expected one of "
                               f"{ARM_ANGLES})")

    def maps(self, spec, rng, n, context):
        lo, hi = spec.obstacles
        circles = random_circles(rng, n, lo, hi)
        return {"maps": configuration_space(circles, spec.size, spec.arm_angles),
                "circles": circles}

    def finish(self, spec, out):
        out["workspace"] = workspace_image(out["circles"], spec.workspace_size)

    def meta(self, spec):
        return {"arm": {"base": ARM_BASE, "link": ARM_LINK, "workspace": "unit square",
                        "theta": "theta1 = 2*pi*i/M, theta2 = 2*pi*j/M " + (
                    "relative to link 1" if spec.arm_angles == "relative"
                    else "link 2's orientation in the workspace")}}
