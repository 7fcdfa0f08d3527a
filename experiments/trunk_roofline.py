"""How far is the navigation mapper's trunk from what this CPU can do (issue 50, e2e
evaluation)? ``python experiments/trunk_roofline.py [--threads 1]``.

Times the shipped mapper's folded ResNet18 trunk (``NavMapper.folded_trunk``, as
``e2e.evaluate`` runs it) on 256 views at 128 px in fp32 and under bf16 autocast, and a large
matrix product in each precision, on the same threads; prints views a second, the trunk's
GFLOP/s (its multiply-adds counted once per conv and linear layer, times two) and that as a
share of the matrix product's: the ceiling for any rewrite of the convolutions in that
precision. With ``--compile``, also the trunk through ``torch.compile`` (inductor, weights
frozen, so convolutions and their ReLU / residual adds are fused) in bf16, with its compile
time and the largest difference of its logits from the eager trunk's.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from e2e.model import load_e2e  # noqa: E402
from e2e.nav.mapper import normalise  # noqa: E402


def best_of(fn, repeats: int = 3) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def trunk_macs(trunk: torch.nn.Module, x: torch.Tensor) -> int:
    """Multiply-adds of one image through the trunk's convolutions and linear layers."""
    macs = []

    def conv(m, inp, out):
        macs.append(out[0].numel() * m.in_channels // m.groups * m.kernel_size[0]
                    * m.kernel_size[1])

    def linear(m, inp, out):
        macs.append(m.in_features * m.out_features)

    hooks = [m.register_forward_hook(conv) for m in trunk.modules()
             if isinstance(m, torch.nn.Conv2d)]
    hooks += [m.register_forward_hook(linear) for m in trunk.modules()
              if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        trunk(x[:1])
    for h in hooks:
        h.remove()
    return sum(macs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--checkpoint", default="checkpoints/e2e_spt_nav15")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--views", type=int, default=256)
    ap.add_argument("--compile", action="store_true")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    mapper, _, _ = load_e2e(args.checkpoint)
    mapper.eval()
    trunk = mapper.folded_trunk()
    size = mapper.cfg.image_size
    images = torch.randint(0, 256, (args.views, size, size, 3), dtype=torch.uint8)
    x = normalise(images, mapper.mean, mapper.std, mapper.cfg.norm)
    flop = 2 * trunk_macs(trunk, x)
    n = 2048
    a, b = torch.randn(n, n), torch.randn(n, n)
    print(f"{args.checkpoint}: {size} px, {flop / 1e9:.2f} GFLOP a view, "
          f"{torch.get_num_threads()} thread(s)")
    print("| precision | trunk views/s | trunk GFLOP/s | 2048^2 matmul GFLOP/s | trunk / matmul |")
    print("|---|---|---|---|---|")
    for bf16 in (False, True):
        with torch.no_grad(), torch.autocast("cpu", torch.bfloat16, enabled=bf16):
            t = best_of(lambda: trunk(x))
            m = best_of(lambda: a @ b)
        trunk_rate = flop * args.views / t / 1e9
        mm_rate = 2 * n ** 3 / m / 1e9
        print(f"| {'bf16 autocast' if bf16 else 'fp32'} | {args.views / t:.0f} | "
              f"{trunk_rate:.0f} | {mm_rate:.0f} | {trunk_rate / mm_rate:.2f} |")
    if args.compile:
        import torch._inductor.config as inductor

        inductor.freezing = True
        compiled = torch.compile(trunk)
        with torch.no_grad(), torch.autocast("cpu", torch.bfloat16):
            t0 = time.perf_counter()
            compiled(x)
            seconds = time.perf_counter() - t0
            eager_t, compiled_t = best_of(lambda: trunk(x)), best_of(lambda: compiled(x))
            diff = (compiled(x).float() - trunk(x).float()).abs().max().item()
        print(f"torch.compile, bf16: first call {seconds:.0f} s; {args.views / compiled_t:.0f} "
              f"views/s against {args.views / eager_t:.0f} eager ({eager_t / compiled_t:.2f}x); "
              f"max abs difference of the features {diff:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
