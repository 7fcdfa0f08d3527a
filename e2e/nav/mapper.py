"""The navigation mapper (paper Section 3.2, Appendix C): views -> obstacle map.

Each view (an RGB image of a navigable cell looking toward one neighbour) goes through a
ResNet18 convolutional trunk and fully connected layers 512 -> 256 -> 128 -> 1 with a
sigmoid: the probability that the cell *in front of it* is an obstacle. A cell's map value is
the max over the views of its in-crop neighbours that face it (up to 4). Cells that are not
navigable have all-zero images; that image always gives the same prediction, computed once.

With ``reach`` R > 1 (not the paper's) the head has R outputs: the probabilities that the
cells 1, 2, ..., R ahead along the view's line of sight are obstacles, so that with partial
views a kept view can tell about cells whose own neighbours' views were dropped. A cell then
takes the max over the views that face it from the *nearest* distance at which any kept view
does (distance 1 where some neighbour's view faces it, as with R = 1), and the unseen rule
only where no kept view within R cells looks at it. R = 1 is the paper's head exactly.

The trunk is torchvision's ``resnet18(weights=None)``. With ``norm="batch"`` (the default,
torchvision's BatchNorm) a view's training-mode prediction depends a little on the other views
of its batch; ``norm="group"`` (GroupNorm, 32 groups) makes it depend on the view alone, so
``e2e.train``'s encode-once gradient is then exact, at about 1.5x the CPU time per view
(measured: 107 vs 77 training, 511 vs 295 inference images/s at 64 px, bf16, one thread).
``norm="frozen"`` is BatchNorm held on its running statistics in training too (its scale and
shift still learn): exact like GroupNorm at BatchNorm's speed, and training sees the same
function validation does; meant for a trunk started from a trained network (``e2e.nav.depth``),
whose statistics it keeps.
The all-zero image's prediction always goes through BatchNorm's running statistics (as in
evaluation): alone in a batch, its batch statistics would be degenerate.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from e2e.common import planner_input
from planners.grid import ACTIONS
from planners.precision import measured_bf16
from scenes.crops import rotated_view_order

UNSEEN = ("zero_view", "obstacle", "free")
#: Row k: the scene's view index of a crop's view v when the crop is rotated by k.
ROTATED_ORDERS = np.stack([rotated_view_order(k) for k in range(4)])


def unseen_value(rule: str) -> float | None:
    """What ``crop_maps`` puts on cells no navigable neighbour faces: None = the zero image's
    prediction (through the max), 1.0 = obstacle, 0.0 = free (for partial views, where such a
    cell may well be free: ``e2e.evaluate --keep-views``)."""
    return {"zero_view": None, "obstacle": 1.0, "free": 0.0}[rule]


#: ImageNet statistics, the usual input normalisation for a ResNet (no weights are loaded).
MEAN, STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)


@dataclass
class MapperConfig:
    image_size: int = 128  # views are resized to this side before the trunk
    # batch (torchvision's BatchNorm) | frozen (BatchNorm on its running statistics, also in
    # training) | group (GroupNorm, 32 groups)
    norm: str = "batch"
    hidden: tuple[int, ...] = (256, 128)  # fully connected layers after the 512-d trunk
    # cells that no navigable in-crop neighbour faces: "zero_view" (the all-zero image's
    # prediction takes part in the max, as in the paper) or "obstacle" (zero images are left
    # out of the max; such cells are obstacles)
    unseen: str = "zero_view"
    # the planner sees the map thresholded at 0.5 (a binary map, like those it was trained
    # on); in training the gradient passes the threshold as if it were the identity
    # (straight-through), so the mapper cannot lower the loss with in-between values the
    # planner never saw
    binary: bool = False
    # test-time settings, chosen after training on validation (``e2e.evaluate --calibrate``):
    # a view is called obstacle when its probability is at least ``threshold`` (applied as
    # a shift of every logit by -logit(threshold), so the map, its 0.5 threshold and the
    # binary rule all follow it), and ``mirror`` averages each view's logit with that of
    # its mirror image (the same cell in front)
    threshold: float = 0.5
    mirror: bool = False
    # cells along a view's line of sight the head predicts (1: the one in front, the paper's)
    reach: int = 1


def logit_shift(threshold: float) -> float:
    """The logit offset that moves a probability threshold of ``threshold`` to 0.5."""
    if not 0 < threshold < 1:
        raise ValueError(f"a probability threshold lies in (0, 1), got {threshold}")
    return float(np.log(threshold / (1 - threshold)))


NORMS = ("batch", "frozen", "group")


def norm_layers(kind: str) -> str:
    """The layers a norm setting builds: "batch" for batch and frozen (the same weights and
    buffers, so a trunk can move between them), "group" for group."""
    if kind not in NORMS:
        raise ValueError(f"unknown mapper norm '{kind}' (expected one of {NORMS})")
    return "group" if kind == "group" else "batch"


def _norm_layer(kind: str):
    if norm_layers(kind) == "group":
        return lambda channels: nn.GroupNorm(32, channels)
    return nn.BatchNorm2d


def make_trunk(norm: str = "batch") -> nn.Module:
    """torchvision's ResNet18 convolutional trunk, no weights, 512-d output (the mapper's and
    ``e2e.nav.depth.DepthNet``'s, so one can start from the other's)."""
    from torchvision.models import resnet18

    trunk = resnet18(weights=None, norm_layer=_norm_layer(norm))
    trunk.fc = nn.Identity()
    return trunk.to(memory_format=torch.channels_last) if norm_layers(norm) == "batch" else trunk


def normalise(images: torch.Tensor, mean: torch.Tensor, std: torch.Tensor, norm: str
              ) -> torch.Tensor:
    """uint8 images (N, S, S, 3) -> the trunk's float input (N, 3, S, S)."""
    x = images.permute(0, 3, 1, 2).float().div_(255.0)
    x = (x - mean) / std
    # channels_last speeds BatchNorm nets up on CPU; GroupNorm runs faster without it
    return x.contiguous(memory_format=torch.channels_last if norm_layers(norm) == "batch"
                        else torch.contiguous_format)


class NavMapper(nn.Module):
    """``view_logits(images)``: one logit per view; ``forward(views, observed)``: the
    (B, M, M) map the planner is given (in [0, 1], or 0 / 1 with ``binary``) from a batch
    of crops' views."""

    def __init__(self, image_size: int = 128, norm: str = "batch",
                 hidden: tuple[int, ...] | list[int] = (256, 128),
                 unseen: str = "zero_view", binary: bool = False, threshold: float = 0.5,
                 mirror: bool = False, reach: int = 1) -> None:
        super().__init__()
        if unseen not in UNSEEN:
            raise ValueError(f"unknown unseen rule '{unseen}' (expected one of {UNSEEN})")
        if reach < 1:
            raise ValueError(f"a view's reach is at least one cell, got {reach}")
        if reach > 1 and unseen == "zero_view":
            raise ValueError("reach > 1 leaves the zero image out of the map: give the cells "
                             "no view faces a rule (unseen 'obstacle' or 'free')")
        logit_shift(threshold)  # refuses a threshold outside (0, 1)
        self.cfg = MapperConfig(image_size, norm, tuple(hidden), unseen, binary,
                                float(threshold), bool(mirror), int(reach))
        self.config = asdict(self.cfg)
        if reach == 1:  # records before reach existed read the same
            del self.config["reach"]
        self.fold = True  # encode() through folded_trunk() where it can (e2e.benchmark: off)
        self.int8: nn.Module | None = None  # encode()'s int8 trunk where set (e2e.nav.quantize)
        self.trunk = make_trunk(norm)
        layers: list[nn.Module] = []
        width = 512
        for h in self.cfg.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        self.head = nn.Sequential(*layers, nn.Linear(width, self.cfg.reach))
        self.register_buffer("mean", torch.tensor(MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(STD).view(1, 3, 1, 1), persistent=False)

    def train(self, mode: bool = True) -> NavMapper:
        """As ``nn.Module.train``; with ``norm="frozen"`` the BatchNorm layers stay in eval
        mode (their running statistics neither used from the batch nor updated)."""
        super().train(mode)
        if self.cfg.norm == "frozen":
            for m in self.trunk.modules():
                if isinstance(m, nn.BatchNorm2d):
                    m.eval()
        return self

    def view_logits(self, images: torch.Tensor, trunk: nn.Module | None = None
                    ) -> torch.Tensor:
        """(N,) logits for uint8 images (N, S, S, 3), S = ``image_size``, or (N, R) with
        ``reach`` R > 1 (through ``trunk`` in place of the mapper's own, where given:
        ``folded_trunk``)."""
        if images.shape[-3:] != (self.cfg.image_size, self.cfg.image_size, 3):
            raise ValueError(f"views are {tuple(images.shape[-3:])}, the mapper takes "
                             f"{self.cfg.image_size}x{self.cfg.image_size}x3")
        trunk = self.trunk if trunk is None else trunk
        x = normalise(images, self.mean, self.std, self.cfg.norm)
        shape = (-1,) if self.cfg.reach == 1 else (-1, self.cfg.reach)
        logits = self.head(trunk(x)).view(shape).float()
        if self.cfg.mirror:  # the mirror image looks at the same cell
            logits = (logits + self.head(trunk(x.flip(-1))).view(shape).float()) / 2
        if self.cfg.threshold != 0.5:
            logits = logits - logit_shift(self.cfg.threshold)
        return logits

    def folded_trunk(self) -> nn.Module | None:
        """A copy of the trunk with each BatchNorm folded into the convolution before it
        (the same function up to rounding; 1.1-1.4x per evaluated crop on a CPU), while every
        BatchNorm runs on its running statistics (eval mode, or ``norm="frozen"``); None
        otherwise (GroupNorm, or BatchNorm on batch statistics)."""
        from torch.nn.utils.fusion import fuse_conv_bn_eval

        norms = [m for m in self.trunk.modules() if isinstance(m, nn.BatchNorm2d)]
        if not norms or any(m.training for m in norms):
            return None
        with torch.no_grad():
            t = copy.deepcopy(self.trunk).eval()  # convolutions act the same in both modes
            t.conv1, t.bn1 = fuse_conv_bn_eval(t.conv1, t.bn1), nn.Identity()
            for layer in (t.layer1, t.layer2, t.layer3, t.layer4):
                for b in layer:
                    b.conv1, b.bn1 = fuse_conv_bn_eval(b.conv1, b.bn1), nn.Identity()
                    b.conv2, b.bn2 = fuse_conv_bn_eval(b.conv2, b.bn2), nn.Identity()
                    if b.downsample is not None:
                        b.downsample = fuse_conv_bn_eval(*b.downsample)
        return t.to(memory_format=torch.channels_last)

    @torch.no_grad()
    def encode(self, images: torch.Tensor, chunk: int = 256, bf16: bool = False
               ) -> torch.Tensor:
        """``view_logits`` without gradient, ``chunk`` images at a time (bf16 autocast if
        asked), through ``folded_trunk`` where BatchNorm allows it, or through the int8 trunk
        where ``e2e.nav.quantize.load_int8`` gave one (bf16 then does not apply)."""
        fold = self.fold and len(images) >= 128  # where the copy pays off
        if self.int8 is not None:
            trunk, bf16 = self.int8, False
        else:
            trunk = self.folded_trunk() if fold else None
        out = [torch.zeros(0, device=images.device)]
        for i in range(0, len(images), chunk):
            with torch.autocast(images.device.type, torch.bfloat16, enabled=bf16):
                out.append(self.view_logits(images[i: i + chunk], trunk))
        return torch.cat(out)

    def by_cell(self, values: torch.Tensor) -> torch.Tensor:
        """Per-view values of cells' four views in order (4 N,) or (4 N, R) -> (N, 4), or
        (N, 4, R) with ``reach`` R > 1: what :func:`crop_maps` takes."""
        return values.reshape(-1, 4) if self.cfg.reach == 1 else values.reshape(
            -1, 4, self.cfg.reach)

    def zero_logit(self) -> torch.Tensor:
        """The logit of the all-zero image (cells that are not navigable), a scalar (the
        nearest cell's with ``reach`` > 1), with BatchNorm on its running statistics in
        training too."""
        s = self.cfg.image_size
        norms = [m for m in self.trunk.modules() if isinstance(m, nn.BatchNorm2d)]
        modes = [m.training for m in norms]
        for m in norms:
            m.eval()
        try:
            return self.view_logits(torch.zeros(1, s, s, 3, dtype=torch.uint8,
                                                device=self.mean.device)).reshape(-1)[0]
        finally:
            for m, mode in zip(norms, modes, strict=True):
                m.train(mode)

    def forward(self, views: torch.Tensor, observed: torch.Tensor) -> torch.Tensor:
        """Maps (B, M, M) from views uint8 (B, M, M, 4, S, S, 3) already in crop order
        (view k faces the crop's action k) and ``observed`` (B, M, M) bool, the cells that
        have views (the others are all-zero images and get the zero image's prediction)."""
        b, m = views.shape[:2]
        probs = self.by_cell(torch.sigmoid(self.view_logits(views[observed].flatten(0, 1))))
        zero = torch.sigmoid(self.zero_logit())
        index = torch.full((b, m, m), -1, dtype=torch.long, device=views.device)
        index[observed] = torch.arange(len(probs), device=views.device)
        identity = torch.zeros(b, dtype=torch.long, device=views.device)
        maps = crop_maps(probs, zero, index, identity, unseen_value(self.cfg.unseen))
        return planner_input(maps, self.cfg.binary)


def crop_maps(probs: torch.Tensor, zero: torch.Tensor, cell_index: torch.Tensor,
              rotation: torch.Tensor, unseen: float | None = None) -> torch.Tensor:
    """(B, M, M) maps from per-view obstacle probabilities.

    ``probs`` (N, 4): view k of cell n in the *scene's* order (view k faces the scene's
    action k); ``zero``: the all-zero image's probability; ``cell_index`` (B, M, M) indexes
    ``probs`` (-1: no views); ``rotation`` (B,): crop b was rotated by ``np.rot90(., k)``,
    so its view v is the scene's view ``rotated_view_order(k)[v]``. The map value at (r, c)
    is the max over the neighbours n = (r, c) - a_v inside the crop of n's view v, the one
    that faces (r, c). With ``unseen`` given, the zero images are left out of the max and
    cells with no navigable neighbour in the crop get ``unseen``.

    ``probs`` (N, 4, R), a mapper of ``reach`` R > 1 (``unseen`` must be given): entry d - 1
    is the view's probability for the cell d ahead; a cell takes the max over the views that
    face it from the nearest distance d at which some in-crop cell with views does, and
    ``unseen`` where none does within R.
    """
    reach = 1 if probs.dim() == 2 else probs.shape[-1]
    if reach > 1 and unseen is None:
        raise ValueError("a mapper of reach > 1 needs a rule for the cells no view faces")
    n = len(probs)
    if unseen is not None:
        zero = torch.zeros_like(zero)  # probabilities are > 0: a 0 never wins the max
    order = torch.as_tensor(ROTATED_ORDERS, device=probs.device)[rotation.long()]  # (B, 4)
    flat = cell_index[..., None] * 4 + order[:, None, None, :]  # (B, M, M, 4)
    flat = torch.where(cell_index[..., None] >= 0, flat, torch.full_like(flat, 4 * n))
    out = None
    for d in range(reach, 0, -1):  # the nearest distance last: it wins where it sees
        p = probs if reach == 1 else probs[..., d - 1]
        table = torch.cat([p.reshape(-1), zero.reshape(1)])  # last entry: the zero image
        out_d = aggregate(table[flat], d)  # (B, M, M, 4) -> (B, M, M), view v in crop order
        if unseen is None:
            return out_d
        seen = faced_at(cell_index, d)
        out = torch.where(seen, out_d, torch.full_like(out_d, unseen) if out is None else out)
    return out


def faced_at(cell_index: torch.Tensor, d: int) -> torch.Tensor:
    """(B, M, M) bool: the cells that some in-crop cell with views faces from ``d`` cells
    away (d = 1: a neighbour)."""
    seen = (cell_index >= 0)[..., None].expand(*cell_index.shape, 4).float()
    return aggregate(seen, d) > 0


def faced_cells(cell_index: torch.Tensor, reach: int = 1) -> torch.Tensor:
    """(B, M, M) bool: the cells that some in-crop cell with views faces from at most
    ``reach`` cells away (1: the neighbours, the paper's)."""
    out = faced_at(cell_index, 1)
    for d in range(2, reach + 1):
        out = out | faced_at(cell_index, d)
    return out


def aggregate(view_probs: torch.Tensor, d: int = 1) -> torch.Tensor:
    """(B, M, M) from (B, M, M, 4): out[r, c] = max_v view_probs[(r, c) - d a_v, v] over the
    cells ``d`` steps back inside the map (values are >= 0, so the zero padding never
    wins)."""
    b, m, w, _ = view_probs.shape
    padded = torch.nn.functional.pad(view_probs.permute(0, 3, 1, 2), (d, d, d, d))
    faced = [padded[:, v, d - d * dr: d - d * dr + m, d - d * dc: d - d * dc + w]
             for v, (dr, dc) in enumerate(ACTIONS)]
    return torch.stack(faced, 0).amax(0)


def mapper_bf16(requested: bool, mapper: NavMapper, device: torch.device) -> bool:
    """A ``--bf16`` request for the navigation mapper, kept only where a small forward pass of
    this mapper (32 views) is measured faster under bf16 autocast than in fp32
    (``planners.precision.measured_bf16``); the mapper's mode is left as it was."""
    if not requested:
        return False
    size = mapper.cfg.image_size
    images = torch.zeros(32, size, size, 3, dtype=torch.uint8, device=device)
    was = mapper.training
    mapper.eval()  # no BatchNorm statistics move
    try:
        return measured_bf16(True, lambda bf16: mapper.encode(images, 32, bf16),
                             ("nav mapper", size), device.type, what=f"the {size} px mapper")
    finally:
        mapper.train(was)
