"""The paper's larger maps (Tables 1 and 2 at nav M = 30 / 50, manip M = 36) as one resumable
queue of training legs, for a 2-core CPU (docs/large_maps.md has the budget).

    python scripts/large_maps.py status              # every leg: step, validation, ETA
    python scripts/large_maps.py run spt             # lane "spt": its legs in order
    python scripts/large_maps.py run conv            # lane "conv": GPPN's and VIN's legs
    python scripts/large_maps.py plan                # the legs and what each trains on
    python scripts/large_maps.py ship spt_nav30      # a finished run's best leg -> checkpoints/
    python scripts/large_maps.py run spt --only spt_nav30 --device cuda --threads 16 --minutes 8
                                                     # one run on a GPU, stopped resumably at 8 min

A *run* (say ``spt_nav30``) is one cosine schedule over ``MAPS`` training maps, cut into
legs of ``LEG_MAPS`` maps (``spt_nav30_l1`` ...). Leg 1 starts (``--init``) from the shipped
M = 15 / 18 checkpoint of the same model (M = 50 from the finished M = 30 run), every later leg
from the leg before; each leg takes its share of the one schedule (``--schedule-offset``,
``--schedule-steps``) with a fresh optimiser and a short warm-up, so the chain is recorded in
each checkpoint's ``init``. A finished leg leaves its best-on-validation weights in
``checkpoints/archive/large/NAME`` and its log in ``results/large/NAME_log.csv`` (tracked, small:
what survives a move to another machine); its resume state stays in the queue's run folder
(``$SPT_QUEUE_RUNS``, default ``~/.cache/spatial-planning-transformers/queue``, outside the
checkout so that a checkout laid anew keeps it), so rerunning the same command resumes a cut
leg where it was, or on a new machine restarts that one leg from its start.

Equal budgets within a size: every model sees the same maps (``MAPS``) in the same legs. K by
the paper's rule, measured on this machine (``results/large/k_rule_*.json``).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from fileio import atomic_write  # noqa: E402

PY = os.environ.get("PY", str(REPO / ".venv" / "bin" / "python"))
KEPT = REPO / "checkpoints" / "archive" / "large"
RESULTS = REPO / "results" / "large"
BATCH = 32
LEG_MAPS = 50_000


def queue_runs() -> Path:
    default = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) \
        / "spatial-planning-transformers" / "queue"
    return Path(os.environ.get("SPT_QUEUE_RUNS", default))


@dataclass(frozen=True)
class Run:
    """One model at one size: ``maps`` training maps in legs of ``LEG_MAPS``."""
    model: str
    domain: str  # nav30 | nav50 | manip36
    maps: int
    lr: float  # the schedule's peak
    model_args: tuple[str, ...] = ()
    start: str = ""  # leg 1's --init
    train_args: tuple[str, ...] = ()  # more planners.train flags
    variant: str = ""  # tells apart runs of one model on one domain's data

    @property
    def name(self) -> str:
        return f"{self.model}_{self.domain}" + (f"_{self.variant}" if self.variant else "")

    @property
    def legs(self) -> int:
        return -(-self.maps // LEG_MAPS)

    def leg(self, k: int) -> str:
        return f"{self.name}_l{k}"

    def leg_steps(self) -> int:
        return LEG_MAPS // BATCH


#: K: GPPN (the shipped 64 channels) by the paper's rule as planners.benchmark --choose-k
#: measures it on this machine (the largest multiple of 10 within 1.1x SPT's inference time;
#: results/large/k_rule_*.json): K = 10 at M = 30, 20 at M = 36 and 50. VIN fits any K up
#: to the search's 400 (a VIN iteration is a tiny convolution on a CPU), so, as the paper tunes
#: K on validation and our M = 15 search chose K = 2M (30 over 60), VIN takes K = 2M (70 at 36).
#: docs/large_maps.md has the measurements.
RUNS = {r.name: r for r in (
    Run("spt", "nav30", 200_000, 4e-4, start="checkpoints/spt_nav15"),
    Run("gppn", "nav30", 200_000, 5.7e-4, ("k=10", "hidden=64"), start="checkpoints/gppn_nav15"),
    Run("vin", "nav30", 200_000, 1.7e-3, ("k=60",), start="checkpoints/vin_nav15"),
    # the anytime agent's 30 x 30 window: SPT fine-tuned on Fast Marching distances, one leg,
    # from the finished nav 30 run (as spt_nav15_fmm was from spt_nav15, at its rate 3e-4)
    Run("spt", "nav30_fmm", 50_000, 3e-4, start="spt_nav30"),
    # ... and one more leg on 30 x 30 crops of the bundled training scenes' slices (the walls
    # its distances leaked through: experiments/scene_crops_probe.py), chosen on the validation
    # scenes' crops, at the same rate. The loss leaves out the free cells the goal cannot
    # reach (a tenth of these crops' free cells): with them in, the first try lost 5 points of
    # validation accuracy in 750 steps while its MSE fell (docs/large_maps.md)
    Run("spt", "nav30_fmm_scenes", 50_000, 3e-4, start="spt_nav30_fmm",
        train_args=("--ignore-unreachable",), variant="reach"),
    Run("spt", "manip36", 200_000, 4e-4, start="checkpoints/spt_manip18"),
    Run("gppn", "manip36", 200_000, 5.7e-4, ("k=20", "hidden=64"),
        start="checkpoints/gppn_manip18"),
    Run("vin", "manip36", 200_000, 1.7e-3, ("k=70",), start="checkpoints/vin_manip18"),
    Run("spt", "nav50", 100_000, 2e-4, start="spt_nav30"),
    Run("gppn", "nav50", 100_000, 3e-4, ("k=20", "hidden=64"), start="gppn_nav30"),
    Run("vin", "nav50", 100_000, 1e-3, ("k=100",), start="vin_nav30"),
)}
#: The lanes, each on one thread beside the other: the answer (SPT against GPPN at nav 30)
#: first (and its Fast Marching fine-tune for the anytime agent), then manipulation 36, then
#: nav 50; VIN is cheap and rides in GPPN's lane.
LANES = {
    "spt": ("spt_nav30", "spt_nav30_fmm", "spt_nav30_fmm_scenes_reach", "spt_manip36",
            "spt_nav50"),
    "conv": ("gppn_nav30", "vin_nav30", "gppn_manip36", "vin_manip36", "gppn_nav50",
             "vin_nav50"),
}


def augment(domain: str) -> str:
    return "conventions" if domain.startswith("manip") else "dihedral"


def finished(leg: str) -> bool:
    return (KEPT / f"{leg}.json").exists() and (RESULTS / f"{leg}_log.csv").exists()


def init_of(run: Run, k: int) -> str:
    """Leg k's start: leg k - 1's kept checkpoint, or for leg 1 the run's start (the last leg
    of another run when ``start`` names one)."""
    if k > 1:
        return str(KEPT / run.leg(k - 1))
    if run.start in RUNS:
        before = RUNS[run.start]
        return str(KEPT / before.leg(before.legs))
    return run.start


#: ``run``'s exit code when ``--minutes`` ran out: the running leg saved its step; rerun it.
STOPPED = 4


def leg_command(run: Run, k: int, threads: int, device: str = "cpu") -> list[str]:
    steps = run.leg_steps()
    return [PY, "-m", "planners.train", "--model", run.model,
            *[f"--model-arg={a}" for a in run.model_args],
            "--data", f"data/{run.domain}_train.npz", "--val", f"data/{run.domain}_val.npz",
            "--init", init_of(run, k), "--steps", str(steps),
            "--schedule-offset", str((k - 1) * steps), "--schedule-steps", str(run.legs * steps),
            "--batch-size", str(BATCH), "--optimizer", "adamw", "--lr", str(run.lr),
            "--schedule", "cosine", "--warmup-steps", "100", "--grad-clip", "1.0",
            "--augment", augment(run.domain), "--seed", str(k),
            "--val-every", "250", "--val-maps", "1000", "--save-every", "50",
            "--log-every", "50", "--threads", str(threads), "--device", device,
            "--out", str(queue_runs() / "best" / run.leg(k)),
            "--run-dir", str(queue_runs() / run.leg(k)), *run.train_args]


def need(*sets: str) -> None:
    """Make the missing data/NAME.npz with scripts/datasets.sh's settings."""
    missing = [s for s in sets if not (REPO / "data" / f"{s}.npz").exists()]
    if missing:
        subprocess.run(["bash", "-c", 'source scripts/datasets.sh && need "$@"', "need",
                        *missing], cwd=REPO, check=True, env={**os.environ, "PY": PY})


def copy_atomic(src: Path, dst: Path) -> None:
    """Copy ``src`` to ``dst`` through a temp file beside it, then rename: never a partial
    ``dst``."""
    atomic_write(dst, lambda tmp: shutil.copyfile(src, tmp))


def copy_pair(src: Path, dst: Path) -> None:
    """A checkpoint pair ``src.{safetensors,json}`` to ``dst.*``, the JSON last: it marks the
    pair complete."""
    for suffix in (".safetensors", ".json"):
        copy_atomic(src.with_name(src.name + suffix), dst.with_name(dst.name + suffix))


def keep(run: Run, k: int) -> None:
    """A finished leg's best weights and log into the tracked folders (temp, then rename)."""
    leg = run.leg(k)
    KEPT.mkdir(parents=True, exist_ok=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    copy_pair(queue_runs() / "best" / leg, KEPT / leg)
    copy_atomic(queue_runs() / leg / "log.csv", RESULTS / f"{leg}_log.csv")


def leg_complete(run: Run, k: int) -> bool:
    """Whether leg k's trainer reached its last step (its resume state says so): only then is
    its best checkpoint the leg's, to keep."""
    resume = queue_runs() / run.leg(k) / "resume.json"
    return resume.exists() and json.loads(resume.read_text())["step"] >= run.leg_steps()


def run_leg(command: list[str], deadline: float | None) -> int:
    """Run a leg's trainer; at ``deadline`` (``time.time()``) send it SIGTERM, on which it
    finishes its step, saves its resume state and stops (:data:`STOPPED`)."""
    proc = subprocess.Popen(command, cwd=REPO)
    try:
        rc = proc.wait(None if deadline is None else max(0.0, deadline - time.time()))
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGTERM)
        proc.wait()
        return STOPPED
    except BaseException:  # Ctrl-C or SIGTERM of the lane: the trainer saves and stops too
        proc.send_signal(signal.SIGTERM)
        proc.wait()
        raise
    return rc


class LaneStopped(Exception):
    """The lane itself got SIGTERM (``kill PID``, the end of a session)."""


def stop_on_sigterm() -> None:
    """Make SIGTERM of the lane an exception, so that :func:`run_leg` passes it on to its
    trainer, which saves its step, instead of the lane dying and leaving the trainer running
    on its own (Python's default for SIGTERM)."""
    def handler(signum, frame):
        raise LaneStopped
    signal.signal(signal.SIGTERM, handler)


def run_lane(lane: str, threads: int, only: str = "", device: str = "cpu",
             minutes: float = 0.0) -> int:
    """Train a lane's legs in order, skipping the kept ones; ``minutes`` (0: no limit): stop
    resumably after that much wall time (:data:`STOPPED`)."""
    if only and only not in LANES[lane]:
        print(f"{only}: not a run of lane {lane} ({', '.join(LANES[lane])})", file=sys.stderr)
        return 2
    deadline = time.time() + 60 * minutes if minutes else None
    for name in LANES[lane]:
        run = RUNS[name]
        if only and name != only:
            continue
        need(f"{run.domain}_train", f"{run.domain}_val")
        for k in range(1, run.legs + 1):
            if finished(run.leg(k)):
                continue
            start = init_of(run, k)
            if not (REPO / start).with_suffix(".json").exists():  # REPO / absolute = absolute
                print(f"{run.leg(k)}: waits for {start} (another lane's)", file=sys.stderr)
                return 3
            if deadline is not None and time.time() >= deadline:
                return STOPPED
            print(f"== {run.leg(k)} (from {Path(start).name})", file=sys.stderr, flush=True)
            rc = run_leg(leg_command(run, k, threads, device), deadline)
            if rc == STOPPED:
                print(f"{run.leg(k)}: stopped after {minutes:g} min, its step saved; rerun "
                      "the same command to resume", file=sys.stderr)
            if rc:
                return rc
            if not leg_complete(run, k):
                print(f"{run.leg(k)}: the trainer stopped before its last step; not kept",
                      file=sys.stderr)
                return STOPPED
            keep(run, k)
    return 0


def leg_state(run: Run, k: int) -> dict:
    """What a leg has done: steps, the last validation, seconds a step, from its log."""
    leg = run.leg(k)
    log = RESULTS / f"{leg}_log.csv"
    if not log.exists():
        log = queue_runs() / leg / "log.csv"
    state = {"leg": leg, "steps": run.leg_steps(), "step": 0, "val": None, "best": None,
             "s_per_step": None, "done": finished(leg)}
    if not log.exists():
        return state
    with log.open() as f:
        rows = list(csv.DictReader(f))
    if rows:
        last = rows[-1]
        state["step"] = int(last["step"])
        state["s_per_step"] = float(last["seconds"]) / max(1, int(last["step"]))
        vals = [float(r["val_accuracy"]) for r in rows if r.get("val_accuracy")]
        state["val"] = vals[-1] if vals else None
        state["best"] = max(vals) if vals else None
    return state


def status() -> int:
    """Each leg's step, last and best validation, seconds a step and time left; a leg not
    begun is estimated at its run's measured rate, and runs with none are counted apart."""
    print(f"queue run folder: {queue_runs()}")
    print(f"{'leg':<18} {'step':>11} {'last val':>9} {'best val':>9} {'s/step':>7} {'ETA':>9}")
    for lane, names in LANES.items():
        print(f"-- lane {lane}")
        left, unknown = 0.0, 0
        for name in names:
            run = RUNS[name]
            states = [leg_state(run, k) for k in range(1, run.legs + 1)]
            rates = [s["s_per_step"] for s in states if s["s_per_step"]]
            for s in states:
                rate = s["s_per_step"] or (rates[-1] if rates else None)
                todo = 0 if s["done"] else run.leg_steps() - s["step"]
                if todo and rate:
                    left += todo * rate
                elif todo:
                    unknown += 1
                eta = ("done" if s["done"] else f"{todo * rate / 3600:.1f} h" if rate else "-")
                val = f"{100 * s['val']:.2f}" if s["val"] is not None else "-"
                best = f"{100 * s['best']:.2f}" if s["best"] is not None else "-"
                rs = f"{s['s_per_step']:.2f}" if s["s_per_step"] else "-"
                print(f"{s['leg']:<18} {s['step']:>5}/{s['steps']:<5} {val:>9} {best:>9} "
                      f"{rs:>7} {eta:>9}")
        print(f"   lane {lane}: {left / 3600:.1f} h left at the measured rates"
              + (f", and {unknown} legs of runs not begun" if unknown else ""))
    return 0


def ship(name: str, threads: int = 2) -> int:
    """Ship a finished run: score each leg's kept checkpoint on the whole validation set
    (``data/<domain>_val.npz``, 5,000 maps; the legs chose their best on 1,000 of them), copy
    the best (a tie: the later leg) to ``checkpoints/NAME``, and record the scores and the
    choice in ``results/large/NAME_ship.json``. No test set is read."""
    if name not in RUNS:
        print(f"unknown run {name} ({', '.join(RUNS)})", file=sys.stderr)
        return 2
    run = RUNS[name]
    legs = [run.leg(k) for k in range(1, run.legs + 1)]
    if not all(finished(leg) for leg in legs):
        print(f"{name}: not finished (legs kept: "
              f"{', '.join(leg for leg in legs if finished(leg)) or 'none'})", file=sys.stderr)
        return 3
    val = f"data/{run.domain}_val.npz"
    need(f"{run.domain}_val")
    scores = {}
    for leg in legs:
        out = RESULTS / f"{leg}_val.json"
        if not out.exists():
            subprocess.run([PY, "-m", "planners.evaluate", "--checkpoint", str(KEPT / leg),
                            "--data", val, "--threads", str(threads), "--json", str(out)],
                           cwd=REPO, check=True)
        scores[leg] = json.loads(out.read_text())["accuracy"]
    best = max(reversed(legs), key=lambda leg: scores[leg])
    copy_pair(KEPT / best, REPO / "checkpoints" / name)
    record = {"run": name, "validation": val, "accuracy_by_leg": scores, "shipped": best,
              "checkpoint": f"checkpoints/{name}"}
    atomic_write(RESULTS / f"{name}_ship.json",
                 lambda tmp: Path(tmp).write_text(json.dumps(record, indent=2) + "\n"))
    print(f"{name}: shipped {best} ({100 * scores[best]:.2f}% on {val}) as checkpoints/{name}; "
          + ", ".join(f"{leg} {100 * a:.2f}" for leg, a in scores.items()))
    return 0


def plan() -> int:
    for lane, names in LANES.items():
        print(f"lane {lane}:")
        for name in names:
            run = RUNS[name]
            print(f"  {name}: {run.maps:,} maps in {run.legs} legs of {run.leg_steps()} steps "
                  f"(batch {BATCH}), peak lr {run.lr}, {' '.join(run.model_args) or 'defaults'}"
                  f", from {run.start}"
                  + (f", {' '.join(run.train_args)}" if run.train_args else ""))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python scripts/large_maps.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="train a lane's legs in order (rerun to resume)")
    r.add_argument("lane", choices=sorted(LANES))
    r.add_argument("--threads", type=int, default=1)
    r.add_argument("--only", default="", help="only this run of the lane (e.g. spt_nav30)")
    r.add_argument("--device", default="cpu", help="the trainer's torch device (cuda on a GPU)")
    r.add_argument("--minutes", type=float, default=0.0,
                   help="stop resumably after this many minutes (exit 4); 0: no limit")
    sh = sub.add_parser("ship", help="a finished run's best leg on validation -> checkpoints/")
    sh.add_argument("name", help="a run, e.g. spt_nav30")
    sh.add_argument("--threads", type=int, default=2)
    sub.add_parser("status", help="each leg's step, validation and ETA")
    sub.add_parser("plan", help="the legs")
    args = ap.parse_args(argv)
    if args.what == "run":
        t = time.time()
        stop_on_sigterm()
        try:
            rc = run_lane(args.lane, args.threads, args.only, args.device, args.minutes)
        except LaneStopped:
            print(f"lane {args.lane}: stopped by SIGTERM, its trainer's step saved; rerun the "
                  "same command to resume", file=sys.stderr)
            rc = STOPPED
        print(f"lane {args.lane}: exit {rc} after {(time.time() - t) / 3600:.2f} h",
              file=sys.stderr)
        return rc
    if args.what == "ship":
        return ship(args.name, args.threads)
    return status() if args.what == "status" else plan()


if __name__ == "__main__":
    sys.exit(main())
