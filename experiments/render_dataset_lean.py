"""Does the whole rendering command get faster with the lean frames and with a scene split over
processes, and does it write the same files?
``python experiments/render_dataset_lean.py MESH [--rounds 2] [--out /tmp/rd]``.

Runs ``python -m e2e.render_dataset MESH --out OUT/<path><round>`` in fresh processes, in
alternating rounds: *before* as before 1.1 (every ``ViewRenderer`` made with ``lean=False``,
pyrender's ``render``, and one process, ``--workers 1``), *one* the lean frames in one process
(``--workers 1``), *default* as it comes (one process per core, at most four: a single scene's
views files split over them); prints each run's wall time and its ratio to *before* in the same
round, then compares every file the first round wrote with *before*'s, byte for byte
(``scene.json`` and ``summary.json`` hold the run's timings, so they differ).
"""

from __future__ import annotations

import argparse
import filecmp
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CODE = ("import sys, functools\n"
        "import renderers.offscreen as o\n"
        "if sys.argv[1] == 'before':\n"
        "    o.ViewRenderer.__init__ = functools.partialmethod(o.ViewRenderer.__init__,\n"
        "                                                      lean=False)\n"
        "from e2e.render_dataset import main\n"
        "sys.exit(main(sys.argv[2:]))\n")


def files(d: Path) -> list[Path]:
    return sorted(q.relative_to(d) for q in d.rglob("*") if q.is_file())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("/tmp/render_dataset_lean"))
    args = ap.parse_args(argv)
    shutil.rmtree(args.out, ignore_errors=True)
    paths = {"before": ["--workers", "1"], "one": ["--workers", "1"], "default": []}
    for rnd in range(args.rounds):
        seconds = {}
        for path, extra in paths.items():
            out = args.out / f"{path}{rnd}"
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", CODE, path, args.mesh, "--out",
                                   str(out), *extra], cwd=REPO, capture_output=True, text=True)
            if proc.returncode != 0:
                print(proc.stderr[-3000:], file=sys.stderr)
                return 1
            seconds[path] = time.perf_counter() - t0
            print(f"{path}, round {rnd + 1}: {seconds[path]:.1f} s "
                  f"({seconds['before'] / seconds[path]:.2f}x before)", flush=True)
    a = args.out / "before0"
    for path in ("one", "default"):
        b = args.out / f"{path}0"
        if files(a) != files(b):
            print(f"{path} and before wrote different files")
            return 1
        differ = [str(f) for f in files(a) if not filecmp.cmp(a / f, b / f, shallow=False)]
        print(f"{path}: {len(files(a))} files, differing from before: "
              f"{', '.join(differ) or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
