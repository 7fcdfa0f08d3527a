"""Scoring a navigation mapper scene by scene: the trivial map's steps, the cells where the map
matters, kept views (``--keep-views``), and ``evaluate_scenes``, which ``e2e.train``'s
validation and ``e2e.evaluate`` share."""

from __future__ import annotations

import time
import zlib
from collections import Counter

import numpy as np
import torch

from e2e.common import planner_input
from e2e.nav.dataset import RenderedScenes, used_cells
from e2e.nav.mapper import NavMapper, crop_maps, faced_cells, unseen_value
from planners.exact import action_distances
from planners.metrics import action_correct
from planners.models import GridPlanner


def trivial_plan_correct(faced: np.ndarray, goals: np.ndarray, dist: np.ndarray,
                         true_map: np.ndarray) -> np.ndarray:
    """Per cell, whether planning *exactly* on the trivial map (free where some navigable cell
    of the crop faces it, the goal free too) takes a correct step on the true map. Where it
    does not, a map can matter: the cells where the map learned from the views must differ
    from the trivial map for the step to be right."""
    trivial = (~faced).astype(np.uint8)
    trivial[np.arange(len(goals)), goals[:, 0], goals[:, 1]] = 0
    exact = action_distances(trivial, goals).astype(np.float32)
    exact[exact < 0] = np.float32(1e6)  # trivial-map obstacles and cells cut off: never chosen
    return action_correct(exact, dist, true_map)[0]


class Scorer:
    """Running totals of the e2e metrics over crops, per scene and in all."""

    def __init__(self) -> None:
        self.rows: dict[str, Counter] = {}

    def add(self, scene: str, pred_map, true_map, pred, dist, faced, goals) -> None:
        """``faced``: the cells some navigable cell of the crop faces (all a mapper sees);
        ``goals`` (n, 2): the crops' goals."""
        correct, counted = action_correct(pred, dist, true_map)
        matters = counted & ~trivial_plan_correct(faced, goals, dist, true_map)
        said, wall = pred_map >= 0.5, true_map == 1
        right = said == wall
        self.rows.setdefault(scene, Counter()).update({
            "map_right": float(right.mean((1, 2)).sum()), "correct": int(correct.sum()),
            "counted": int(counted.sum()), "matters": int(matters.sum()),
            "matters_correct": int((correct & matters).sum()),
            "squared": float(((pred.astype(np.float64) - dist) ** 2).sum()), "maps": len(pred),
            "faced_right": int((right & faced).sum()), "faced": int(faced.sum()),
            "faced_wall": int((wall & faced).sum()),
            "faced_wall_said": int((said & wall & faced).sum()),
            "faced_free": int((~wall & faced).sum()),
            "faced_free_said": int((said & ~wall & faced).sum())})

    @staticmethod
    def _metrics(r: Counter, cells_per_map: int) -> dict:
        def ratio(a: float, b: float) -> float:
            return a / b if b else float("nan")

        return {"map_accuracy": r["map_right"] / r["maps"],
                "plan_accuracy": ratio(r["correct"], r["counted"]),
                "mse": r["squared"] / (r["maps"] * cells_per_map), "maps": r["maps"],
                "cells": r["counted"], "map_accuracy_faced": ratio(r["faced_right"], r["faced"]),
                "obstacle_recall_faced": ratio(r["faced_wall_said"], r["faced_wall"]),
                "false_obstacle_rate_faced": ratio(r["faced_free_said"], r["faced_free"]),
                "plan_accuracy_where_map_matters": ratio(r["matters_correct"], r["matters"]),
                "cells_where_map_matters": r["matters"], "counts": dict(r)}

    def result(self, m: int) -> dict:
        total = sum(self.rows.values(), Counter())
        return {**self._metrics(total, m * m),
                "by_scene": {s: self._metrics(r, m * m) for s, r in self.rows.items()}}


def kept_cells(scene: str, cells: np.ndarray, fraction: float, seed: int = 0) -> np.ndarray:
    """Bool over ``cells`` (a scene's cell numbers): the navigable cells whose views a mapper
    is given when only ``fraction`` of them are (``evaluate_scenes(keep_views=...)``). Each
    cell is kept or not by a draw of its own, seeded by ``seed`` and the scene's name, so a
    cell is kept in every crop that uses it, whatever the other crops."""
    if not 0 < fraction <= 1:
        raise ValueError(f"the fraction of views kept must be in (0, 1], got {fraction}")
    if fraction == 1:
        return np.ones(len(cells), bool)
    n = int(cells.max()) + 1 if len(cells) else 0
    draws = np.random.default_rng([seed, zlib.crc32(scene.encode())]).random(n)
    return draws[cells] < fraction


def drop_views(cells: np.ndarray, local: np.ndarray, kept: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """``used_cells``'s pair with the cells not ``kept`` taken out: those cells have no
    views any more (index -1), the kept ones are renumbered in order."""
    renumber = np.full(len(cells) + 1, -1, local.dtype)  # the last entry maps -1 to -1
    renumber[np.flatnonzero(kept)] = np.arange(int(kept.sum()))
    return cells[kept], renumber[local]


def share_kept(p: float) -> str:
    """The key of a share of views kept in records (``0.5``, ``0.25``, ``1``)."""
    return f"{p:g}"


def recorded_unseen(info: dict, keep_views: float) -> tuple[str | None, str]:
    """The unseen rule a navigation checkpoint's record chose on validation for this share of
    views kept (``e2e.evaluate --choose-unseen``), and where it came from; (None, why) where
    the record has no choice for it (the mapper's trained rule then applies)."""
    chosen = info.get("unseen_choice", {}).get("chosen", {})
    key = share_kept(keep_views)
    if key in chosen:
        return chosen[key], f"chosen on validation for P = {key} (e2e.evaluate --choose-unseen)"
    if keep_views == 1:
        return None, "the mapper's trained rule (all views)"
    return None, (f"no rule recorded for P = {key} (recorded: {', '.join(chosen) or 'none'}); "
                  "the mapper's trained rule")


class EncodedViews:
    """``evaluate_scenes``'s ``view_probs`` for a NavMapper: per scene, the obstacle
    probabilities of every view that the first ``max_maps`` crops use, encoded once and kept,
    from which any share of views kept reads its cells' rows. Scoring many shares or rules
    then encodes each view once, and a share's numbers do not depend on how many views were
    encoded together (``e2e.evaluate --keep-views`` goes through it too)."""

    def __init__(self, mapper: NavMapper, data: RenderedScenes, max_maps: int = 0,
                 chunk: int = 256, bf16: bool = False) -> None:
        self.mapper, self.data, self.max_maps = mapper, data, max_maps
        self.chunk, self.bf16 = chunk, bf16
        self.device = next(mapper.parameters()).device
        self.cache: dict[int, tuple[np.ndarray, torch.Tensor]] = {}
        with torch.no_grad():
            self.zero = torch.sigmoid(mapper.zero_logit()).cpu()

    def __call__(self, s: int, cells: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        if s not in self.cache:
            crops = self.data.crops[s]
            n = min(len(crops["goals"]), self.max_maps or len(crops["goals"]))
            every, _ = used_cells(crops["cell_index"][:n])
            images = torch.from_numpy(self.data.views(s, every, keep=False)).to(self.device)
            logits = self.mapper.encode(images.flatten(0, 1), self.chunk, self.bf16)
            self.cache[s] = (every, self.mapper.by_cell(torch.sigmoid(logits)).cpu())
        every, probs = self.cache[s]
        rows = np.searchsorted(every, cells)
        if len(cells) and ((rows >= len(every)).any() or (every[rows] != cells).any()):
            raise ValueError(f"scene {self.data.names[s]}: asked for cells its crops do not use")
        return probs[torch.from_numpy(rows)], self.zero


def evaluate_scenes(mapper: NavMapper | str, planner: GridPlanner, data: RenderedScenes,
                    max_maps: int = 0, batch: int = 64, chunk: int = 256, bf16: bool = False,
                    progress: bool = False, unseen: str | None = None,
                    view_probs=None, keep_views: float = 1.0, keep_seed: int = 0) -> dict:
    """Score crops scene by scene: every view a scene's crops use is encoded once.

    ``mapper`` may also be ``"oracle"`` (the true map goes to the planner), ``"trivial"``
    (a cell is free when a navigable cell inside the crop faces it, else an obstacle) or an
    ``e2e.nav.classical.ClassicalMapper`` (the trivial map plus the cells its depth sees occupied).
    ``unseen`` overrides the mapper's rule for cells no navigable neighbour faces (for the
    "views" map: the cells without views that no kept view faces).
    ``view_probs(s, cells)``, where given, supplies a NavMapper's per-view probabilities
    (len(cells), 4) and the zero image's for scene ``s`` in place of encoding the views
    (``e2e.evaluate --calibrate`` scores many settings from one encoding).
    ``mapper="views"`` is the map read off where views exist (free exactly at the cells that
    have views): the rendered crops have views at every navigable cell and nowhere else, so
    with all views kept this *is* the true map. ``keep_views`` < 1 gives every mapper the
    views of that fraction of the navigable cells only (``kept_cells``, seeded by
    ``keep_seed``), the others looking like cells without views: then where views exist no
    longer tells the map, and a mapper must read the cells it is not given from the images
    of their neighbours; the true map is the same. The Classical mapper then reads the depth
    of the kept cells' views only.
    Returns the ``e2e.evaluate`` fields: map_accuracy, plan_accuracy, mse, maps, cells,
    ms_per_map (all time, views decoded and encoded included, over all maps), by_scene, and
    map_accuracy_faced: over the cells that some navigable cell of the crop faces only (all
    others are settled by the unseen rule), pooled over crops; on those cells too,
    obstacle_recall_faced (true obstacles predicted obstacle) and false_obstacle_rate_faced
    (free cells predicted obstacle: the errors that close paths); and
    plan_accuracy_where_map_matters over cells_where_map_matters, the counted cells where
    planning exactly on the trivial map steps wrong (``trivial_plan_correct``): where plan
    accuracy can tell a learned map from the trivial one.
    """
    from tqdm import tqdm

    from e2e.nav.classical import ClassicalMapper

    if not 0 < keep_views <= 1:
        raise ValueError(f"the share of views kept must be in (0, 1], got {keep_views}")
    device = next(iter(planner.parameters()), torch.zeros(0)).device
    planner.eval()
    if isinstance(mapper, NavMapper):
        mapper.eval()
    rule = unseen or (mapper.cfg.unseen if isinstance(mapper, NavMapper) else "obstacle")
    unseen = unseen_value(rule)
    if isinstance(mapper, NavMapper) and view_probs is None and keep_views < 1:
        view_probs = EncodedViews(mapper, data, max_maps, chunk, bf16)
    scorer, t0 = Scorer(), time.perf_counter()
    m = 0
    for s in tqdm(range(len(data)), disable=not progress, desc="scenes", unit="scene"):
        crops = data.crops[s]
        n = min(len(crops["goals"]), max_maps or len(crops["goals"]))
        cells, local = used_cells(crops["cell_index"][:n])
        kept = None
        if keep_views < 1:
            kept = kept_cells(data.names[s], cells, keep_views, keep_seed)
            cells, local = drop_views(cells, local, kept)
        evidence = None
        if isinstance(mapper, ClassicalMapper):  # the trivial map + band-point obstacles
            evidence = torch.from_numpy(mapper.obstacles(data, s, n, kept)).float()
        if mapper in ("trivial", "views") or evidence is not None:  # every view says free
            probs, zero = torch.zeros(len(cells), 4), torch.zeros(())
        elif view_probs is not None:
            probs, zero = view_probs(s, cells)
        elif isinstance(mapper, NavMapper):
            images = torch.from_numpy(data.views(s, cells, keep=False)).to(device)
            probs = mapper.by_cell(torch.sigmoid(mapper.encode(images.flatten(0, 1), chunk,
                                                               bf16)))
            with torch.no_grad():
                zero = torch.sigmoid(mapper.zero_logit())
        for i in range(0, n, batch):
            sl = slice(i, min(i + batch, n))
            true_map = crops["maps"][sl]
            goals = torch.from_numpy(crops["goals"][sl]).long().to(device)
            with torch.no_grad():
                if mapper == "oracle":
                    pred_map = torch.from_numpy(true_map).float().to(device)
                elif mapper == "views":  # free exactly where a cell has views
                    index = torch.from_numpy(local[sl]).to(device)
                    pred_map = (index < 0).float()
                    if unseen is not None:  # cells without views that no kept view faces
                        known = (index >= 0) | faced_cells(index)
                        pred_map = torch.where(known, pred_map, torch.full_like(pred_map, unseen))
                else:
                    pred_map = crop_maps(probs.to(device), zero.to(device),
                                         torch.from_numpy(local[sl]).to(device),
                                         torch.from_numpy(crops["rotation"][sl]).to(device),
                                         unseen)
                    if isinstance(mapper, NavMapper):
                        pred_map = planner_input(pred_map, mapper.cfg.binary)
                    if evidence is not None:
                        pred_map = torch.maximum(pred_map, evidence[sl].to(device))
                pred = planner(pred_map, goals).float()
            scorer.add(data.names[s], pred_map.cpu().numpy(), true_map, pred.cpu().numpy(),
                       crops["dist"][sl], faced_cells(torch.from_numpy(local[sl])).numpy(),
                       crops["goals"][sl])
            m = true_map.shape[-1]
    out = scorer.result(m)
    out["ms_per_map"] = 1000 * (time.perf_counter() - t0) / max(out["maps"], 1)
    return out
