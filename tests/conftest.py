from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
#: The bundled meshes by name (links into scenes/, plus two test-only meshes), and maps
MESHES = REPO / "tests" / "meshes"
MAPS = REPO / "planners" / "real_maps"


def run_torchrun(procs: int | str, port: int, module: str, args: list[str],
                 timeout: int = 300, **env: str) -> None:
    """``torchrun --nproc_per_node PROCS -m MODULE ARGS`` from the repository, beside this
    Python; fails the test with the tail of its stderr if it does not exit 0."""
    import os
    import subprocess
    import sys

    torchrun = os.path.join(os.path.dirname(sys.executable), "torchrun")
    cmd = [torchrun, "--nproc_per_node", str(procs), "--master_port", str(port), "-m", module,
           *args]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-3000:]


def is_commit(value: str) -> bool:
    """A hex commit id (maybe "-dirty") in a git checkout; "unknown" only outside one."""
    import re

    if not (REPO / ".git").exists():
        return value == "unknown"
    return re.fullmatch(r"[0-9a-f]{40}(-dirty)?", value) is not None


def assert_same_resume(a: Path, b: Path) -> None:
    """Two runs (run dirs ``a`` and ``b``) left resume states with the same keys and
    bit-identical tensors (weights, optimiser, everything saved)."""
    import torch
    from safetensors.torch import load_file

    ta, tb = load_file(a / "resume.safetensors"), load_file(b / "resume.safetensors")
    assert ta.keys() == tb.keys()
    for k in ta:
        assert torch.equal(ta[k], tb[k]), k


def signal_at(monkeypatch, module, name: str, step: int, step_of, signum: int = 15) -> None:
    """Make the training step ``module.name`` send this process ``signum`` (SIGTERM) while it
    runs step ``step`` (1-based); ``step_of(*args)`` is the 0-based step its arguments name."""
    import os

    real = getattr(module, name)
    sent = []

    def stepping(*args, **kw):
        if step_of(*args) + 1 == step and not sent:
            sent.append(os.kill(os.getpid(), signum))
        return real(*args, **kw)

    monkeypatch.setattr(module, name, stepping)


@pytest.fixture
def shared_maps() -> Path:
    if not MAPS.is_dir():
        pytest.skip(f"{MAPS} not found (the bundled building maps)")
    return MAPS


def reference_distances(obstacle: np.ndarray, goal: tuple[int, int], torus: bool) -> np.ndarray:
    """Independent ground truth: relax d(v) = min(d(v), d(u) + 1) over every edge until no
    distance changes (Bellman-Ford with unit weights), in plain Python."""
    h, w = obstacle.shape
    inf = 10**9
    d = [[inf] * w for _ in range(h)]
    d[goal[0]][goal[1]] = 0
    changed = True
    while changed:
        changed = False
        for r in range(h):
            for c in range(w):
                if obstacle[r][c]:
                    continue
                for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    nr, nc = r + dr, c + dc
                    if torus:
                        nr, nc = nr % h, nc % w
                    elif not (0 <= nr < h and 0 <= nc < w):
                        continue
                    if not obstacle[nr][nc] and d[nr][nc] + 1 < d[r][c]:
                        d[r][c] = d[nr][nc] + 1
                        changed = True
    out = np.array(d)
    out[(out >= inf) | np.asarray(obstacle, bool)] = -1
    return out


def run_osmesa(code: str, timeout: int = 300) -> str:
    """What Python ``code`` prints, run in a subprocess from the repository's root (a process
    holds one GL platform, so OSMesa checks run apart); skips where OSMesa is not installed."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout)
    if proc.returncode != 0 and "OSMesa" in proc.stderr:
        pytest.skip("OSMesa is not installed")
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout
