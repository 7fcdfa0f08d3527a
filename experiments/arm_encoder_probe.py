"""How fast can the arm mapper learn the configuration space at all? A diagnostic, not a model.

    python experiments/arm_encoder_probe.py --encoder grid polar --steps 750 --json OUT.json

Trains ``e2e.arm.mapper.ArmMapper`` (each ``--encoder``) *directly* on the true configuration spaces
of the first 40k training maps (binary cross-entropy, batch 32, AdamW, one-cycle schedule),
scoring map accuracy on the first 1,000 validation maps every 250 steps. The labels never
reach a shipped model: this only says which encoder learns faster, before an end-to-end run
(which learns from distances alone) is spent on it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from e2e.arm.mapper import ENCODERS, ArmMapper  # noqa: E402


def probe(encoder: str, steps: int, lr: float, train: dict, val: dict) -> list[dict]:
    torch.manual_seed(0)
    mapper = ArmMapper(encoder=encoder)
    opt = torch.optim.AdamW(mapper.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=steps,
                                                pct_start=0.08)
    gen = torch.Generator().manual_seed(0)
    rows, t0 = [], time.time()
    for step in range(1, steps + 1):
        mapper.train()
        idx = torch.randint(len(train["w"]), (32,), generator=gen)
        loss = nn.functional.binary_cross_entropy_with_logits(mapper.logits(train["w"][idx]),
                                                              train["y"][idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 250 == 0 or step == steps:
            mapper.eval()
            with torch.no_grad():
                acc = torch.cat([((mapper.logits(val["w"][i:i + 250]) >= 0) ==
                                  (val["y"][i:i + 250] > 0.5)).float().mean((1, 2))
                                 for i in range(0, len(val["w"]), 250)]).mean().item()
            rows.append({"encoder": encoder, "step": step, "loss": loss.item(),
                         "val_map_accuracy": acc, "seconds": time.time() - t0})
            print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--encoder", nargs="+", choices=ENCODERS, default=list(ENCODERS))
    ap.add_argument("--steps", type=int, default=750)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--train", default="data/manip18_train.npz")
    ap.add_argument("--val", default="data/manip18_val.npz")
    ap.add_argument("--json", default="")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    tr, va = np.load(args.train), np.load(args.val)
    train = {"w": torch.from_numpy(tr["workspace"][:40000]).float(),
             "y": torch.from_numpy(tr["maps"][:40000]).float()}
    val = {"w": torch.from_numpy(va["workspace"][:1000]).float(),
           "y": torch.from_numpy(va["maps"][:1000]).float()}
    rows = [r for e in args.encoder for r in probe(e, args.steps, args.lr, train, val)]
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"args": vars(args), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
