"""int8 inference for the navigation mapper's trunk on a CPU (since 1.1).

    python -m e2e.nav.quantize checkpoints/e2e_spt_nav15 --data data/e2e/calib
    python -m e2e.evaluate --checkpoint checkpoints/e2e_spt_nav15 --int8 --data data/e2e/val

The folded ResNet18 trunk (``NavMapper.folded_trunk``) runs at the CPU's fp32 matrix-product
rate already (``experiments/trunk_roofline.py``), so evaluating a crop faster needs less
arithmetic: post-training static quantisation (PyTorch's FX graph mode) turns every
convolution into an int8 one, weights per output channel, activations per tensor; the head
(512 -> 256 -> 128 -> 1) stays in fp32. The activations' ranges are measured once on views of
*training* scenes (``calibrate``: the minimum and maximum each quantised activation reaches)
and stored beside the checkpoint as ``NAME.int8.json``, a few kilobytes; ``int8_trunk`` builds
the quantised trunk from the checkpoint and that file alone, the same on every machine with the
same engine. The file names the weights it was measured with (their sha256) and is refused
for any other. What quantisation costs in map and plan accuracy is measured, not assumed:
``python -m e2e.benchmark --evaluate CHECKPOINT --int8`` scores fp32 and int8 side by side on
the same crops.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from fileio import atomic_write
from planners.checkpoints import CheckpointError, locate, weights_sha256

#: the quantised engines tried, best first (``engine``); each must be in
#: ``torch.backends.quantized.supported_engines``
ENGINES = ("onednn", "x86", "fbgemm")


def sidecar(checkpoint: str | Path) -> Path:
    """Where a checkpoint's int8 calibration lives: ``NAME.int8.json`` beside it."""
    return locate(checkpoint).with_suffix(".int8.json")


def engine(name: str | None = None) -> str:
    """The quantised engine to use: ``name`` if given (refused if this torch lacks it), else
    the first of ``ENGINES`` this torch supports."""
    have = torch.backends.quantized.supported_engines
    if name is not None:
        if name not in have:
            raise ValueError(f"quantised engine '{name}' is not in this torch "
                             f"({', '.join(e for e in have if e != 'none')})")
        return name
    for e in ENGINES:
        if e in have:
            return e
    raise RuntimeError("this torch has no int8 CPU engine (onednn, x86, fbgemm)")


def _qconfig(eng: str):
    from torch.ao.quantization import QConfig, QConfigMapping
    from torch.ao.quantization.observer import MinMaxObserver, default_per_channel_weight_observer

    # the x86 / fbgemm kernels keep activations to 7 bits (no int16 overflow without VNNI)
    act = MinMaxObserver.with_args(dtype=torch.quint8, reduce_range=eng != "onednn")
    return QConfigMapping().set_global(QConfig(activation=act,
                                               weight=default_per_channel_weight_observer))


def _without_identities(trunk: nn.Module) -> nn.Module:
    """The trunk traced, with the ``nn.Identity`` left where each BatchNorm was folded taken
    out, so that every convolution meets its ReLU and the two fuse into one int8 op."""
    gm = torch.fx.symbolic_trace(trunk)
    for node in list(gm.graph.nodes):
        if node.op == "call_module" and isinstance(gm.get_submodule(node.target), nn.Identity):
            node.replace_all_uses_with(node.args[0])
            gm.graph.erase_node(node)
    gm.graph.lint()
    gm.recompile()
    return gm


def _prepared(trunk: nn.Module, eng: str, size: int) -> nn.Module:
    from torch.ao.quantization.quantize_fx import prepare_fx

    trunk = _without_identities(trunk.eval())  # a folded copy already (``_trunk``)
    torch.backends.quantized.engine = eng
    example = (torch.zeros(1, 3, size, size),)
    with warnings.catch_warnings():  # torch.ao's deprecation notices, said once per call
        warnings.simplefilter("ignore")
        return prepare_fx(trunk, _qconfig(eng), example)


def _observers(model: nn.Module) -> dict[str, nn.Module]:
    from torch.ao.quantization.observer import MinMaxObserver

    return {name: m for name, m in model.named_modules()
            if isinstance(m, MinMaxObserver) and name.startswith("activation_post_process")}


def _converted(prepared: nn.Module) -> nn.Module:
    from torch.ao.quantization.quantize_fx import convert_fx

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return convert_fx(prepared).eval()


def _trunk(mapper) -> nn.Module:
    trunk = mapper.folded_trunk()
    if trunk is None:
        raise ValueError("int8 needs a BatchNorm trunk on its running statistics (norm "
                         f"'batch' or 'frozen', eval mode); this mapper's norm is "
                         f"'{mapper.cfg.norm}'")
    return trunk


@torch.no_grad()
def calibrate(mapper, images: torch.Tensor, eng: str | None = None, chunk: int = 64) -> dict:
    """The activation ranges of ``mapper``'s folded trunk over uint8 ``images`` (N, S, S, 3):
    the record ``int8_trunk`` builds from (engine, image size, per observer [min, max])."""
    from e2e.nav.mapper import normalise

    eng = engine(eng)
    mapper.eval()
    model = _prepared(_trunk(mapper), eng, mapper.cfg.image_size)
    for i in range(0, len(images), chunk):
        model(normalise(images[i: i + chunk], mapper.mean, mapper.std, mapper.cfg.norm))
    ranges = {name: [float(o.min_val), float(o.max_val)] for name, o in _observers(model).items()}
    return {"engine": eng, "image_size": mapper.cfg.image_size, "views": len(images),
            "ranges": ranges}


def int8_trunk(mapper, record: dict) -> nn.Module:
    """The quantised folded trunk of ``mapper`` from a ``calibrate`` record (no images)."""
    if record.get("image_size") != mapper.cfg.image_size:
        raise ValueError(f"the int8 record is for {record.get('image_size')} px views, the "
                         f"mapper takes {mapper.cfg.image_size}")
    mapper.eval()
    model = _prepared(_trunk(mapper), engine(record["engine"]), mapper.cfg.image_size)
    obs = _observers(model)
    if set(obs) != set(record["ranges"]):
        raise ValueError("the int8 record's activations do not match this trunk's ("
                         f"{len(record['ranges'])} recorded, {len(obs)} in the trunk)")
    for name, (lo, hi) in record["ranges"].items():
        obs[name].min_val = torch.tensor(lo)
        obs[name].max_val = torch.tensor(hi)
    return _converted(model)


def load_int8(mapper, checkpoint: str | Path, path: str | Path | None = None) -> dict:
    """Give ``mapper`` (loaded from ``checkpoint``) its int8 trunk from ``path`` (default the
    checkpoint's ``NAME.int8.json``): ``NavMapper.encode`` then runs through it. Returns the
    record. A record measured with other weights is refused."""
    path = Path(path) if path else sidecar(checkpoint)
    if not path.exists():
        raise CheckpointError(f"{path}: no int8 calibration for {checkpoint} (make one: "
                                f"python -m e2e.nav.quantize {checkpoint} --data DIR)")
    try:
        record = json.loads(path.read_text())
        sha = record["checkpoint_sha256"]
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise CheckpointError(f"{path}: not an int8 calibration record ({e})") from e
    if sha != weights_sha256(checkpoint):
        raise CheckpointError(f"{path}: measured with other weights than {checkpoint} "
                              "(sha256 differs); calibrate again with e2e.nav.quantize")
    mapper.int8 = int8_trunk(mapper, record)
    return record


def calibration_views(data, count: int, seed: int) -> torch.Tensor:
    """``count`` views drawn without replacement, the same for a seed, from every scene of a
    ``RenderedScenes`` in turn (as evenly as the scenes allow)."""
    from e2e.nav.dataset import used_cells

    rng = np.random.default_rng(seed)
    per = -(-count // len(data))
    out = []
    for s in range(len(data)):
        cells = used_cells(data.crops[s]["cell_index"])[0]
        pick = np.sort(rng.choice(len(cells), min(len(cells), -(-per // 4)), replace=False))
        v = data.views(s, cells[pick])
        out.append(v.reshape(-1, *v.shape[-3:]))
    views = np.concatenate(out)
    return torch.from_numpy(views[np.sort(rng.choice(len(views), min(count, len(views)),
                                                     replace=False))])


def main(argv: list[str] | None = None) -> int:
    from e2e.model import load_e2e
    from e2e.nav.dataset import RenderedDataError, RenderedScenes

    ap = argparse.ArgumentParser(
        prog="python -m e2e.nav.quantize", description="Measure a navigation checkpoint's int8 "
        "activation ranges on views of training scenes; write NAME.int8.json beside it.")
    ap.add_argument("checkpoint")
    ap.add_argument("--data", nargs="+", required=True,
                    help="rendered folder(s) of training scenes (never validation or test)")
    ap.add_argument("--views", type=int, default=512, help="views measured (default 512)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--engine", choices=ENGINES, default=None,
                    help="quantised engine (default the first of onednn, x86, fbgemm here)")
    ap.add_argument("--out", type=Path, default=None, help="default NAME.int8.json")
    args = ap.parse_args(argv)
    try:
        mapper, _, info = load_e2e(args.checkpoint, kind="e2e_nav")
        data = RenderedScenes(args.data, expect=dict(info["view_settings"]),
                              image_size=mapper.cfg.image_size)
        record = calibrate(mapper, calibration_views(data, args.views, args.seed), args.engine)
    except (RenderedDataError, CheckpointError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    record = {"checkpoint": str(args.checkpoint),
              "checkpoint_sha256": weights_sha256(args.checkpoint),
              "calibration_data": [str(d) for d in args.data], "scenes": list(data.names),
              "seed": args.seed, "torch": torch.__version__, **record}
    out = args.out or sidecar(args.checkpoint)
    text = json.dumps(record, indent=1) + "\n"
    atomic_write(out, lambda tmp: Path(tmp).write_text(text))
    print(f"{out}: {len(record['ranges'])} activation ranges from {record['views']} views of "
          f"{len(data)} scenes ({record['engine']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
