"""Planner speed: ``python -m planners.benchmark`` prints ms per map beside the paper's Table 5.

Every timing is taken in this process on the same random navigation maps (0-5
rectangles): the batched BFS over all maps at once, the BFS one map per call, A*
from a random reachable start, and scipy's csgraph Dijkstra (graph built before the
clock starts) as the baseline. Each figure is the median of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from planners import openmp
from planners.allocator import keep_freed_memory
from planners.datasets import DatasetSpec, generate
from planners.exact import action_distances, astar, grid_graph, scipy_dijkstra
from planners.openmp import LIBGOMP_DEFAULT

#: The paper's Table 5, ms per map (averaged over 10000 maps, their machine).
PAPER_TABLE5 = {
    "Dijkstra": {15: 4.17, 30: 43.82, 50: 371.05},
    "A*": {15: 3.02, 30: 35.38, 50: 294.70},
    "SPT": {15: 2.44, 30: 4.72, 50: 18.35},
}
DEFAULT_MAPS = {15: 2000, 30: 1000, 50: 500}
LEARNED_BATCH = {15: 64, 18: 64, 30: 16, 36: 16, 50: 4}


def learned_ms(model, m: int, batch: int, repeats: int, bf16: bool = False,
               seed: int = 0) -> float:
    """ms per map of batched inference of a learned planner on random nav maps of size m
    (median of ``repeats`` timed passes after a warm-up)."""
    return statistics.median(round_robin_ms({"model": model}, m, batch, repeats, seed,
                                            bf16)["model"])


def peak_memory_mb(m: int, bf16: bool = False) -> float:
    """Peak resident memory (MiB) that one SPT forward pass on one MxM map adds, measured
    in a fresh process, after a pass on a 5x5 map (so that what any first call loads, such
    as compiled kernels, is not counted): a thread samples the resident set size
    (/proc/self/statm) every millisecond during the pass; the figure is its maximum minus
    the size just before."""
    import subprocess

    code = (
        "import os, threading, time, torch\n"
        "from planners.models import SPT\n"
        "torch.set_num_threads(1)\n"
        "page = os.sysconf('SC_PAGE_SIZE')\n"
        "rss = lambda: int(open('/proc/self/statm').read().split()[1]) * page\n"
        "model = SPT().eval()\n"
        f"maps, goals = torch.zeros(1, {m}, {m}), torch.zeros(1, 2, dtype=torch.long)\n"
        "with torch.no_grad():  # load what a first call loads (numba's compiled kernels)\n"
        f"    with torch.autocast('cpu', torch.bfloat16, enabled={bf16}):\n"
        "        model(maps[:, :5, :5], goals)\n"
        "peak, done = [0], threading.Event()\n"
        "def sample():\n"
        "    while not done.is_set():\n"
        "        peak[0] = max(peak[0], rss())\n"
        "        time.sleep(0.001)\n"
        "before = rss()\n"
        "t = threading.Thread(target=sample)\n"
        "t.start()\n"
        "with torch.no_grad():\n"
        f"    with torch.autocast('cpu', torch.bfloat16, enabled={bf16}):\n"
        "        model(maps, goals)\n"
        "done.set()\n"
        "t.join()\n"
        "print((max(peak[0], rss()) - before) / 2**20)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def round_robin_ms(models: dict[str, object], m: int, batch: int, repeats: int,
                   seed: int = 0, bf16: bool = False) -> dict[str, list[float]]:
    """ms per map of each learned planner on the same batch of random nav maps of size m,
    timed in turn: every one of ``repeats`` rounds times each model once, so a slow drift of
    the machine (clock, another job) touches all of them alike. One list per model."""
    import torch

    data = generate(DatasetSpec("nav", m, batch, seed=seed), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"])
    times: dict[str, list[float]] = {name: [] for name in models}
    with torch.no_grad(), torch.autocast("cpu", torch.bfloat16, enabled=bf16):
        for model in models.values():
            model.eval()(maps, goals)  # warm-up
        for _ in range(repeats):
            for name, model in models.items():
                t0 = time.perf_counter()
                model(maps, goals)
                times[name].append(1e3 * (time.perf_counter() - t0) / batch)
    return times


#: maps a training step takes at each size in ``spt_paths``
TRAIN_BATCH = {15: 20, 30: 8, 50: 2}
#: the environment of the path before 1.1: libgomp's default spin (no ``planners.openmp``),
#: glibc's allocator as it comes (no ``planners.allocator``), PyTorch's ops for SPT
BEFORE_ENV = {"GOMP_SPINCOUNT": str(LIBGOMP_DEFAULT), "SPT_KEEP_FREED": "0",
              "SPT_CPU_KERNELS": "0"}


def _spt_problem(m: int, batch: int, train_batch: int, seed: int):
    """SPT (seeded), ``batch`` random nav maps and goals of size m, and the training
    step's maps, goals and exact action distances (its first ``train_batch``)."""
    import torch

    from planners.models import SPT

    torch.manual_seed(seed)
    model = SPT()
    data = generate(DatasetSpec("nav", m, batch, seed=seed), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"])
    target = torch.from_numpy(data["dist"][:train_batch]).float()
    return model, maps, goals, maps[:train_batch], goals[:train_batch], target


def _spt_calls(model, maps, goals, tm, tg, target):
    """(inference, training step) of ``model`` on those maps, each taking ``fast``."""
    import torch

    from planners.models.spt_cpu import cpu_kernels

    def infer(fast: bool) -> torch.Tensor:
        with cpu_kernels(fast), torch.no_grad():
            return model.eval()(maps, goals)

    def train_step(fast: bool) -> list[torch.Tensor]:
        with cpu_kernels(fast):
            model.zero_grad(set_to_none=True)
            ((model.train()(tm, tg) - target) ** 2).mean().backward()
        return [p.grad.clone() for p in model.parameters()]

    return infer, train_step


def serve_before() -> None:
    """The child process of ``BeforeProcess``: for each JSON line on stdin ({"m", "batch",
    "train_batch", "seed", "threads", "train"}), one timed call of SPT by PyTorch's ops on
    that problem (made once, with a warm-up call): a JSON line on stdout with its ms and
    the settings it ran under."""
    import torch

    problems: dict = {}
    for line in sys.stdin:
        q = json.loads(line)
        torch.set_num_threads(q["threads"])
        key = (q["m"], q["batch"], q["train_batch"], q["seed"])
        if key not in problems:
            problems[key] = _spt_calls(*_spt_problem(*key))
            for fn in problems[key]:
                fn(False)
        fn = problems[key][1 if q["train"] else 0]
        t0 = time.perf_counter()
        fn(False)
        ms = 1e3 * (time.perf_counter() - t0)
        print(json.dumps({"ms": ms, "GOMP_SPINCOUNT": os.environ.get("GOMP_SPINCOUNT"),
                          "keep_freed_memory": False}), flush=True)


class BeforeProcess:
    """SPT as before 1.1, timed in a process of its own (``BEFORE_ENV``): libgomp's default
    spin and glibc's allocator settings are fixed when a process starts, so they cannot be
    put back inside this one. ``ms`` asks it for one timed call and waits for the answer; the
    process is idle in between, and after each answer ``ms`` waits ``settle`` s so that its
    spinning OpenMP threads are asleep before this process times anything."""

    def __init__(self, settle: float = 0.1) -> None:
        import subprocess

        self.settle = settle
        self.settings: dict = {}
        env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"} | BEFORE_ENV
        self.proc = subprocess.Popen(
            [sys.executable, "-c", "from planners.benchmark import serve_before; "
             "serve_before()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            env=env, cwd=Path(__file__).resolve().parents[1])

    def ms(self, m: int, batch: int, train_batch: int, seed: int, train: bool) -> float:
        import torch

        q = dict(m=m, batch=batch, train_batch=train_batch, seed=seed, train=train,
                 threads=torch.get_num_threads())
        self.proc.stdin.write(json.dumps(q) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("planners.benchmark: the process timing SPT as before 1.1 "
                               f"exited (code {self.proc.wait()})")
        time.sleep(self.settle)
        answer = json.loads(line)
        self.settings = {k: v for k, v in answer.items() if k != "ms"}
        return answer["ms"]

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def spt_paths(m: int, batch: int, repeats: int, seed: int = 0,
              train_batch: int | None = None, before: BeforeProcess | None = None
              ) -> dict[str, float]:
    """SPT in fp32 by PyTorch's ops (``cpu_kernels(False)``: SDPA, ``nn.Linear``) and by its
    CPU fast paths (``planners.models.spt_cpu``), side by side on the same random nav maps:
    ms per map of inference and of a training step (forward, MSE against the exact action
    distances, backward), each pair timed in turn ``repeats`` times after a warm-up, the
    speed-ups as the median of the per-round ratios, and the largest differences of the
    outputs and of the gradients (relative to each tensor's largest entry). With ``before``
    a third path first in each round, on the same maps: PyTorch's ops as before 1.1, in that
    process (``BeforeProcess``: libgomp's default spin, glibc's allocator settings)."""
    tb = train_batch or TRAIN_BATCH.get(m, 2)
    problem = _spt_problem(m, batch, tb, seed)
    infer, train_step = _spt_calls(*problem)
    paths = (["before"] if before is not None else []) + ["torch", "kernels"]
    out = {}
    for name, fn, n in (("", infer, batch), ("train_", train_step, tb)):
        ref, new = fn(False), fn(True)  # warm-up (and the kernels' compilation)
        if name:
            out["train_grad_max_rel_diff"] = max(
                float((a - b).abs().max() / a.abs().max().clamp_min(1e-30))
                for a, b in zip(ref, new, strict=True))
        else:
            out["max_abs_diff"] = float((ref - new).abs().max())
        times: dict[str, list[float]] = {label: [] for label in paths}
        for _ in range(repeats):
            for label in paths:
                if label == "before":
                    ms = before.ms(m, batch, tb, seed, train=bool(name))
                else:
                    t0 = time.perf_counter()
                    fn(label == "kernels")
                    ms = 1e3 * (time.perf_counter() - t0)
                times[label].append(ms / n)
        for label in times:
            out[f"{name}{label}_ms"] = statistics.median(times[label])
        out[f"{name}speedup"] = statistics.median(
            a / b for a, b in zip(times["torch"], times["kernels"], strict=True))
        if "before" in times:
            out[f"{name}speedup_over_before"] = statistics.median(
                a / b for a, b in zip(times["before"], times["kernels"], strict=True))
    return out


def format_paths_table(paths: dict[int, dict[str, float]], threads: int) -> str:
    """A Markdown table of ``spt_paths`` by size, with the paper's SPT time beside it (and
    the path before 1.1 where ``spt_paths`` timed it)."""
    before = all("before_ms" in r for r in paths.values())
    cols = ["M", "inference: PyTorch ops", "CPU fast paths", "speed-up", "max abs diff",
            "training step: PyTorch ops", "CPU fast paths", "speed-up", "max rel grad diff"]
    if before:
        cols += ["before 1.1: inference", "training step", "fast paths over before 1.1: "
                 "inference", "training"]
    cols.append("paper SPT (GPU)")
    lines = [f"SPT fp32, ms per map, {threads} threads: PyTorch's ops against the CPU fast paths "
             "(planners.models.spt_cpu), same maps, timed in turn"
             + ("; before 1.1: PyTorch's ops in a process of their own with libgomp's "
                "default spin and glibc's allocator settings, the others here with "
                f"GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT', 'unset')} "
                "(planners.openmp) and freed memory kept (planners.allocator)"
                if before else ""),
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for m, r in paths.items():
        row = [str(m), f"{r['torch_ms']:.2f}", f"{r['kernels_ms']:.2f}", f"{r['speedup']:.2f}x",
               f"{r['max_abs_diff']:.1e}", f"{r['train_torch_ms']:.1f}",
               f"{r['train_kernels_ms']:.1f}", f"{r['train_speedup']:.2f}x",
               f"{r['train_grad_max_rel_diff']:.1e}"]
        if before:
            row += [f"{r['before_ms']:.2f}", f"{r['train_before_ms']:.1f}",
                    f"{r['speedup_over_before']:.2f}x", f"{r['train_speedup_over_before']:.2f}x"]
        row.append(str(PAPER_TABLE5['SPT'].get(m, '-')))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


#: The paper's rule: a baseline may cost at most this many times SPT's inference time.
K_RULE_RATIO = 1.1


def choose_k(name: str, m: int, repeats: int, k_max: int = 400, torus: bool = False,
             batch: int | None = None, **config: int) -> tuple[int | None, dict[int, dict]]:
    """The paper's rule: the largest K, a multiple of 10, whose inference time is at most
    1.1 x SPT's (up to ``k_max``), on batches of ``batch`` maps (default ``LEARNED_BATCH``).
    Each K tried is timed round-robin with SPT (``round_robin_ms``) and judged by the median
    of the per-round ratios; K is found by doubling, then bisection (time grows with K).
    ``config`` holds other model settings (GPPN's ``hidden``). Returns (K or None,
    {K tried: ms, SPT's ms, ratio})."""
    from planners.models import MODELS, SPT

    batch = batch or LEARNED_BATCH.get(m, 16)
    spt = SPT()
    times: dict[int, dict] = {}

    def fits(k: int) -> bool:
        t = round_robin_ms({"spt": spt, "model": MODELS[name](k=k, torus=torus, **config)},
                           m, batch, repeats)
        ratio = statistics.median(a / b for a, b in zip(t["model"], t["spt"], strict=True))
        times[k] = {"ms": statistics.median(t["model"]), "spt_ms": statistics.median(t["spt"]),
                    "ratio": ratio}
        return ratio <= K_RULE_RATIO

    # time grows with K: double K until it fails the rule, then halve the gap (10-steps)
    lo, hi, k = 0, None, 10
    while True:
        if not fits(k):
            hi = k
            break
        lo = k
        if k >= k_max:
            break
        k = min(2 * k, k_max)
    while hi is not None and hi - lo > 10:
        mid = (lo + hi) // 20 * 10
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo or None, dict(sorted(times.items()))


def k_rule(m: int, batches: list[int], repeats: int, hidden: list[int], torus: bool = False,
           k_max: int = 400) -> dict[int, dict]:
    """The K rule for VIN and GPPN (each width in ``hidden``) at size ``m``, like for like:
    one process, the caller's threads, each candidate timed in turn with SPT on the same
    batch, for each batch size in ``batches``."""
    out: dict[int, dict] = {}
    for batch in batches:
        entry: dict = {}
        k, times = choose_k("vin", m, repeats, k_max, torus, batch)
        entry["vin"] = {"k": k, "times": times}
        for h in hidden:
            k, times = choose_k("gppn", m, repeats, k_max, torus, batch, hidden=h)
            entry[f"gppn_h{h}"] = {"k": k, "times": times}
        out[batch] = entry
    return out


def format_k_table(m: int, rule: dict[int, dict]) -> str:
    """A Markdown table of the K rule at size m: one row per batch size; SPT's ms per map
    (range over the search); per model the K chosen with its ratio to SPT and ms per map,
    and the ratio of the next K (the first over the rule)."""
    models = list(next(iter(rule.values())))
    cols = ["M", "batch", "SPT ms/map"] + [
        f"{n.replace('_h', ' h')}: K (x SPT, ms; next K x SPT)" for n in models]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for batch, e in rule.items():
        spt = [t["spt_ms"] for n in models for t in e[n]["times"].values()]
        row = [str(m), str(batch), f"{min(spt):.2f}-{max(spt):.2f}"]
        for n in models:
            k, times = e[n]["k"], e[n]["times"]
            if k is None:
                row.append(f"none ({times[10]['ratio']:.2f}x at K=10)")
                continue
            cell = f"{k} ({times[k]['ratio']:.2f}x, {times[k]['ms']:.2f}"
            nxt = [t for kk, t in times.items() if kk > k]
            row.append(cell + (f"; {nxt[0]['ratio']:.2f}x)" if nxt else ")"))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_size(m: int, n: int, n_single: int, repeats: int, seed: int) -> dict[str, float]:
    """ms per map of each exact planner on n (batched) / n_single (per map) maps of size m."""
    data = generate(DatasetSpec("nav", m, n, seed=seed), progress=False)
    maps, goals, dist = data["maps"], data["goals"], data["dist"]
    rng = np.random.default_rng(seed)
    starts = []
    for d in dist[:n_single]:
        cand = np.argwhere(d > 0)
        starts.append(cand[rng.integers(len(cand))] if len(cand) else np.argwhere(d == 0)[0])
    graphs = []
    t0 = time.perf_counter()
    for mp in maps[:n_single]:
        graphs.append(grid_graph(mp))
    build = (time.perf_counter() - t0) / n_single
    obst = maps[:n_single] != 0
    action_distances(maps[:4], goals[:4])  # compile outside the clock
    astar(maps[0], starts[0], goals[0])

    def single() -> None:
        for i in range(n_single):
            action_distances(maps[i], goals[i])

    def run_astar() -> None:
        for i in range(n_single):
            astar(maps[i], starts[i], goals[i])

    def run_scipy() -> None:
        for i in range(n_single):
            scipy_dijkstra(graphs[i], goals[i], m, obst[i])

    return {
        "bfs_batched": 1e3 * median_seconds(lambda: action_distances(maps, goals), repeats) / n,
        "bfs_single": 1e3 * median_seconds(single, repeats) / n_single,
        "astar": 1e3 * median_seconds(run_astar, repeats) / n_single,
        "scipy_dijkstra": 1e3 * median_seconds(run_scipy, repeats) / n_single,
        "scipy_graph_build": 1e3 * build,
    }


def format_table(results: dict[int, dict[str, float]]) -> str:
    """A Markdown table of ms per map with ratios and the paper's Table 5 beside it."""
    learned = all("spt_fp32" in r for r in results.values())
    cols = ["M", "BFS batched", "BFS one map", "A*", "scipy Dijkstra (baseline)",
            "batched vs scipy", "batched vs paper Dijkstra"]
    cols += ["SPT fp32", "SPT bf16"] if learned else []
    cols += ["paper Dijkstra", "paper A*"] + (["paper SPT"] if learned else [])
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for m, r in results.items():
        paper = [PAPER_TABLE5[k].get(m) for k in ("Dijkstra", "A*", "SPT")]
        row = [str(m)] + [f"{r[k]:.4f}" for k in ("bfs_batched", "bfs_single", "astar",
                                                  "scipy_dijkstra")]
        row.append(f"{r['scipy_dijkstra'] / r['bfs_batched']:.0f}x")
        row.append(f"{paper[0] / r['bfs_batched']:.0f}x" if paper[0] else "-")
        if learned:
            row += [f"{r['spt_fp32']:.3f}",
                    f"{r['spt_bf16']:.3f}" if "spt_bf16" in r else "-"]
        row += [str(p) if p else "-" for p in paper[: 3 if learned else 2]]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.benchmark", description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[15, 30, 50])
    ap.add_argument("--maps", type=int, default=None,
                    help="maps per size for the batched BFS (default 2000/1000/500)")
    ap.add_argument("--single-maps", type=int, default=200,
                    help="maps per size for the one-map-at-a-time planners (default 200)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--no-learned", action="store_true", help="exact planners only")
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = default)")
    ap.add_argument("--no-bf16", action="store_true",
                    help="SPT in fp32 only: on CPUs without native bf16 (no AVX512-BF16 or AMX) "
                         "autocast emulates it, about 20x slower than fp32 on a 2-core AMD EPYC")
    ap.add_argument("--memory-sizes", type=int, nargs="*", default=[50, 100],
                    help="M for the SPT peak-memory figures (default 50 100)")
    ap.add_argument("--choose-k", type=int, nargs="*", default=[], metavar="M",
                    help="also pick VIN / GPPN's K by the paper's 1.1x-SPT-time rule at these M")
    ap.add_argument("--gppn-hidden", type=int, nargs="*", default=[150], metavar="H",
                    help="GPPN hidden channels to apply the K rule to (paper: 150)")
    ap.add_argument("--torus", action="store_true",
                    help="K rule with circular padding (manipulation maps)")
    ap.add_argument("--k-batch", type=int, nargs="+", default=None, metavar="B",
                    help="batch sizes to time the K rule at (default: 64 at M<=18; "
                         "planners.evaluate's default batch is 256)")
    ap.add_argument("--no-before", action="store_true",
                    help="skip timing SPT as before 1.1 (PyTorch's ops in a process of "
                         "their own: libgomp's default spin, glibc's allocator settings) "
                         "beside the two paths")
    args = ap.parse_args(argv)
    keep_freed = keep_freed_memory()
    results = {}
    for m in args.sizes:
        n = args.maps or DEFAULT_MAPS.get(m, 200)
        results[m] = bench_size(m, n, min(args.single_maps, n), args.repeats, args.seed)
    extra: dict = {}
    if not args.no_learned:
        import torch

        from planners.models import SPT

        if args.threads:
            torch.set_num_threads(args.threads)
        spt = SPT()
        extra["spt_paths"] = {}
        extra["keep_freed_memory"] = keep_freed
        extra["openmp_spin"] = {"state": openmp.STATE,
                                "GOMP_SPINCOUNT": os.environ.get("GOMP_SPINCOUNT")}
        before = None if args.no_before else BeforeProcess()
        for m in args.sizes:
            batch = LEARNED_BATCH.get(m, 4)
            extra["spt_paths"][m] = spt_paths(m, batch, args.repeats, args.seed,
                                              before=before)
            results[m]["spt_fp32"] = learned_ms(spt, m, batch, args.repeats)
            if not args.no_bf16:
                results[m]["spt_bf16"] = learned_ms(spt, m, batch, args.repeats, bf16=True)
        if before is not None:
            before.close()
            extra["before_process"] = before.settings
        extra["spt_peak_memory_mib"] = {
            m: {"fp32": peak_memory_mb(m)}
            | ({} if args.no_bf16 else {"bf16": peak_memory_mb(m, bf16=True)})
            for m in args.memory_sizes}
        extra["choose_k"] = {
            m: k_rule(m, args.k_batch or [LEARNED_BATCH.get(m, 16)], args.repeats,
                      args.gppn_hidden, args.torus) for m in args.choose_k}
    print(f"ms per map, median of {args.repeats}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores; scipy graph built beforehand "
          + ", ".join(f"(M={m}: {r['scipy_graph_build']:.3f} ms)" for m, r in results.items()))
    print(format_table(results))
    if extra.get("spt_paths"):
        import torch

        from planners.models.spt_cpu import measured_choice

        print()
        print(format_paths_table(extra["spt_paths"], torch.get_num_threads()))
        choice = measured_choice()
        extra["spt_fast_paths_chosen"] = choice
        print("chosen by this process's measurement (planners.models.spt_cpu.measured_choice): "
              + ", ".join(f"{path} {mode} {'fast path' if on else 'PyTorch'}"
                          for path in ("attention", "linear")
                          for mode, on in choice[path].items()))
    for m, mem in extra.get("spt_peak_memory_mib", {}).items():
        dense = 8 * (m * m) ** 2 * 4 / 2**20  # one layer's (heads, M^2, M^2) fp32 scores
        bf16 = f", {mem['bf16']:.0f} MiB bf16" if "bf16" in mem else ""
        print(f"SPT peak memory of one M={m} map: {mem['fp32']:.0f} MiB fp32{bf16} (a hand-built "
              f"attention matrix alone would be {dense:.0f} MiB)")
    for m, rule in extra.get("choose_k", {}).items():
        print(f"\nK rule at M={m} ({'circular' if args.torus else 'zero'} padding; the largest "
              f"K, a multiple of 10, within {K_RULE_RATIO}x SPT's ms per map, timed in turn):")
        print(format_k_table(m, rule))
    if args.json:
        Path(args.json).write_text(json.dumps({"ms_per_map": results, "paper": PAPER_TABLE5,
                                               **extra, "args": vars(args)}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
