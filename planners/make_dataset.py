"""Write a planning dataset: ``python -m planners.make_dataset --domain nav --size 15 ...``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from planners.datasets import DOMAINS, TARGETS, DatasetError, DatasetSpec, generate, save_dataset
from planners.domains.manip import ARM_ANGLES
from planners.maps_io import MAP_SUFFIXES, MapFileError
from planners.plots import preview


def expand_sources(paths: list[str]) -> list[str]:
    """Map files named directly, or every ``.yaml`` / ``.map`` / ``.npz`` (mesh slice) under a
    folder."""
    out: list[str] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.rglob("*") if f.suffix in MAP_SUFFIXES and f.is_file())
            if not found:
                raise DatasetError(f"{p}: folder holds no .yaml, .map or .npz map files")
            out += [str(f) for f in found]
        elif p.exists():
            out.append(str(p))
        else:
            raise DatasetError(f"{p}: no such map file")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.make_dataset", description=__doc__)
    ap.add_argument("--domain", required=True, help=f"one of {', '.join(DOMAINS)}")
    ap.add_argument("--size", type=int, default=DatasetSpec.size,
                    help=f"map side M (default {DatasetSpec.size})")
    ap.add_argument("--count", type=int, default=DatasetSpec.count,
                    help=f"number of maps (default {DatasetSpec.count})")
    ap.add_argument("--obstacles", type=int, nargs=2, default=DatasetSpec.obstacles,
                    metavar=("LO", "HI"),
                    help="obstacles per map, uniform in LO..HI (default 0 5; 15 20 = More "
                         "Obstacles)")
    ap.add_argument("--seed", type=int, default=DatasetSpec.seed)
    ap.add_argument("--out", required=True, help="output .npz")
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--source", nargs="+", default=[],
                    help="real: map files (.yaml with pgm/png, MovingAI .map, mesh slices .npz "
                    "from python -m scenes.slice) or folders")
    ap.add_argument("--cell", type=float, default=DatasetSpec.cell,
                    help=f"real: metres per cell ({DatasetSpec.cell})")
    ap.add_argument("--free-range", type=float, nargs=2, default=DatasetSpec.free_range,
                    metavar=("LO", "HI"), help="real: allowed free fraction of a crop")
    ap.add_argument("--workspace-size", type=int, default=DatasetSpec.workspace_size,
                    help="manip: pixels P of the workspace image (default "
                    f"{DatasetSpec.workspace_size})")
    ap.add_argument("--arm-angles", choices=ARM_ANGLES, default=DatasetSpec.arm_angles,
                    help="manip: theta2 relative to link 1 (default) or link 2's orientation "
                    "in the workspace (absolute): the two readings of the paper's Appendix B")
    ap.add_argument("--target", choices=TARGETS, default=DatasetSpec.target,
                    help="dist: action distances (default) or Fast Marching distances in "
                    "cells (bounded maps only; the anytime agent's planners)")
    ap.add_argument("--preview", metavar="PNG", help="also draw the first maps to this PNG")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        spec = DatasetSpec(domain=args.domain, size=args.size, count=args.count,
                           obstacles=tuple(args.obstacles), seed=args.seed,
                           workspace_size=args.workspace_size, arm_angles=args.arm_angles,
                           cell=args.cell,
                           free_range=tuple(args.free_range), target=args.target,
                           sources=expand_sources(args.source))
        t0 = time.perf_counter()
        data = generate(spec, workers=args.workers, progress=not args.quiet)
        save_dataset(args.out, data)
        if args.preview:
            preview(data, args.preview)
    except (DatasetError, MapFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: {len(data['maps'])} maps of {args.size}x{args.size} "
          f"({args.domain}) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
