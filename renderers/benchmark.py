"""Rendering speed: ``python -m renderers.benchmark [MESH]`` prints views per second.

For each GL platform (EGL, OSMesa), one process and ``--workers`` processes at once
render the four views of random navigable cells of the mesh (default: the bundled
small house) at 128x128; the figure is views rendered / wall time, scene set-up
excluded. Each is run three ways: as the renderer draws by default (parts prepared by
``renderers.meshprep``, vertices clustered at ``--cluster`` m, ``--msaa`` samples, frames
drawn by ``renderers.offscreen._LeanFrames``), *before 1.1* (the same settings, every frame
through pyrender's ``render``: the same pixels) and as the baseline (the parts uploaded as
loaded, pyrender's own 4x multisampling); the table gives the ratios. The default and
before 1.1 alternate ``--rounds`` times (the median of each). Also the seconds to load and
to slice the mesh. Each platform runs in fresh processes, since a process can hold only one.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from renderers.settings import COMPASS, ViewSettings

DEFAULT_MESH = (Path(__file__).resolve().parents[1] / "scenes" / "train" / "small_house"
                / "scene.glb")

#: The baseline: pyrender as it draws a loaded mesh, except that its shader programs are kept
#: across frames (stock pyrender compiles them again every frame on OSMesa and grows by
#: megabytes a view: the out-of-memory kill once seen here; on EGL it keeps them itself).
BASELINE = {"prepare": False, "msaa": 4, "cluster": 0.0, "shading": "pbr", "lean": False}


def worker(mesh: str, gl: str, views: int, image_size: int, seed: int,
           settings: dict, subdivide: int = 0) -> dict:
    """Render ``views`` views in this process; returns timings (set-up excluded), the
    mesh's faces and this process's peak resident memory."""
    import resource

    from renderers.offscreen import ViewRenderer
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    t0 = time.perf_counter()
    m = load_mesh(mesh)
    for _ in range(subdivide):  # each face into four: a dense mesh, like a scan's
        m.parts = [p.subdivide() for p in m.parts]
    t1 = time.perf_counter()
    s = slice_mesh(m)
    t2 = time.perf_counter()
    cells = np.argwhere(s.navigable)
    pick = cells[np.random.default_rng(seed).integers(len(cells), size=-(-views // 4))]
    with ViewRenderer(m.parts, image_size, gl=gl, **settings) as r:
        view = ViewSettings()
        r.render((0.0, 0.0, view.camera_height), COMPASS[0])  # the first compiles shaders
        start = time.perf_counter()
        n = 0
        for row, col in pick:
            pos = s.cell_centre(row, col, view.camera_height)
            for d in COMPASS:
                r.render(pos, d, pitch=view.pitch)
                n += 1
        seconds = time.perf_counter() - start
    return {"views": n, "seconds": seconds, "load_s": t1 - t0, "slice_s": t2 - t1,
            "start": start, "end": start + seconds, "faces": len(m.triangles),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def run(mesh: str, gl: str, workers: int, views: int, image_size: int, settings: dict,
        lp_threads: int, subdivide: int = 0) -> dict:
    cmd = [sys.executable, "-m", "renderers.benchmark", mesh, "--worker", "--gl", gl,
           "--views", str(views), "--image-size", str(image_size),
           "--settings", json.dumps(settings), "--subdivide", str(subdivide)]
    env = dict(os.environ)
    if lp_threads:
        env["LP_NUM_THREADS"] = str(lp_threads)
    procs = [subprocess.Popen(cmd + ["--seed", str(i)], stdout=subprocess.PIPE, text=True,
                              env=env) for i in range(workers)]
    outs = []
    for p in procs:
        out, _ = p.communicate()
        if p.returncode != 0:
            return {"error": f"{gl} worker exited with {p.returncode}"}
        outs.append(json.loads(out.strip().splitlines()[-1]))
    wall = max(o["end"] for o in outs) - min(o["start"] for o in outs)
    total = sum(o["views"] for o in outs)
    return {"views_per_s": total / wall, "views": total, "load_s": outs[0]["load_s"],
            "slice_s": outs[0]["slice_s"], "faces": outs[0]["faces"],
            "peak_mb": max(o["peak_mb"] for o in outs)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m renderers.benchmark", description=__doc__)
    ap.add_argument("mesh", nargs="?", default=str(DEFAULT_MESH))
    ap.add_argument("--views", type=int, default=400, help="views per process (400)")
    ap.add_argument("--baseline-views", type=int, default=0,
                    help="views per process for the baseline (default: --views; pyrender "
                         "as loaded on OSMesa grows by megabytes a view)")
    ap.add_argument("--workers", type=int, default=2, help="processes at once (2)")
    ViewSettings.add_arguments(ap, ("image_size",))
    ap.add_argument("--gl", nargs="+", default=["egl", "osmesa"])
    ViewSettings.add_arguments(ap, ("cluster", "msaa", "shading"))
    ap.add_argument("--lp-threads", type=int, default=1,
                    help="LP_NUM_THREADS, llvmpipe's raster threads per process when "
                         "several run at once (1; 0 = Mesa's default, one per core)")
    ap.add_argument("--subdivide", type=int, default=0, metavar="K",
                    help="split every face into four K times first (K = 2 makes the small "
                    "house's 146k faces 2.3 million: a scan-like mesh)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="rounds of before 1.1 and the default, in turn (1; the median)")
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--settings", default="{}", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        from renderers.offscreen import select_gl

        select_gl(args.gl[0])
        print(json.dumps(worker(args.mesh, args.gl[0], args.views, args.image_size, args.seed,
                                json.loads(args.settings), args.subdivide)))
        return 0
    ours = {"prepare": True, "msaa": args.msaa, "cluster": args.cluster,
            "shading": args.shading}
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    results = {}
    for gl in args.gl:
        for n in sorted({1, args.workers}):
            lp = args.lp_threads if n > 1 else 0

            def timed(settings: dict, views: int, gl=gl, n=n, lp=lp) -> dict:
                return run(args.mesh, gl, n, views, args.image_size, settings, lp,
                           args.subdivide)

            r = {"baseline": timed(BASELINE, args.baseline_views or args.views)}
            rounds = [(timed({**ours, "lean": False}, args.views), timed(ours, args.views))
                      for _ in range(args.rounds)]
            for k, name in enumerate(("before_1_1", "default")):
                runs = [pair[k] for pair in rounds]
                failed = next((x for x in runs if "error" in x), None)
                r[name] = failed or {**runs[0], "views_per_s": statistics.median(
                    x["views_per_s"] for x in runs), "rounds": [x["views_per_s"] for x in runs],
                    "peak_mb": max(x["peak_mb"] for x in runs)}
            results[f"{gl} x{n}"] = r
    print(f"{Path(args.mesh).parent.name}, {args.image_size}x{args.image_size}, "
          f"{args.views} views per process ({args.baseline_views or args.views} for the "
          f"baseline); default: cluster {args.cluster} m, msaa "
          f"{args.msaa}, {args.shading} shading, lean frames; before 1.1: the same through "
          "pyrender's render; baseline: parts as loaded, msaa 4, pbr "
          "(programs kept across frames); "
          f"LP_NUM_THREADS={args.lp_threads or 'default'} when processes > 1; "
          f"median of {args.rounds} round(s) for before 1.1 and the default")
    print("| GL | processes | baseline views/s | before 1.1 views/s | default views/s | "
          "default vs baseline | default vs before 1.1 | peak MB per process "
          "(baseline / before 1.1 / default) |")
    print("|---|---|---|---|---|---|---|---|")
    for key, r in results.items():
        gl, n = key.split(" x")
        base, old, new = r["baseline"], r["before_1_1"], r["default"]
        if any("error" in x for x in (base, old, new)):
            print(f"| {gl} | {n} | {base.get('error', '')} | {old.get('error', '')} | "
                  f"{new.get('error', '')} | | | |")
            continue
        print(f"| {gl} | {n} | {base['views_per_s']:.0f} | {old['views_per_s']:.0f} | "
              f"{new['views_per_s']:.0f} | {new['views_per_s'] / base['views_per_s']:.1f}x | "
              f"{new['views_per_s'] / old['views_per_s']:.2f}x | {base['peak_mb']:.0f} / "
              f"{old['peak_mb']:.0f} / {new['peak_mb']:.0f} |")
    first = next((r["default"] for r in results.values() if "error" not in r["default"]),
                 None)
    if first:
        print(f"{first['faces']} faces; load{' and subdivide' if args.subdivide else ''} "
              f"{first['load_s']:.2f} s, slice {first['slice_s']:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
