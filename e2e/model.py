"""The end-to-end model: a mapper (navigation ``NavMapper`` or the arm's ``ArmMapper``) in
front of a (pretrained) planner, and its checkpoints; the scene-at-a-time navigation
evaluation that ``e2e.train`` and ``e2e.evaluate`` share is ``e2e.nav.scoring``.

A checkpoint ``NAME.safetensors`` holds ``mapper.*`` and ``planner.*`` weights (the planner's
too, so a fine-tuned one is kept and a frozen one needs no second file); ``NAME.json`` holds
the mapper settings, the planner's model, settings, source checkpoint and its SHA-256, the
rendered data's view settings, training settings, seed, metrics and git commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from e2e.arm.mapper import ArmMapper
from e2e.nav.mapper import NavMapper
from fileio import atomic_write
from planners.checkpoints import (
    SHIPPED,
    CheckpointError,
    load_domain_planner,
    locate,
    read_pair,
    stem,
    weights_sha256,
    write_pair,
)
from planners.models import MODELS, GridPlanner

#: The checkpoint kinds: the mapper class each one holds.
KINDS = {"e2e_nav": NavMapper, "e2e_manip": ArmMapper}
REPO = SHIPPED.parent


def load_planner(name: str, checkpoint: str | Path | None, torus: bool = False
                 ) -> tuple[GridPlanner, dict]:
    """A shipped (or given) planner checkpoint, with its provenance for the e2e JSON:
    ``checkpoints/NAME_nav15`` by default, ``NAME_manip18`` with ``torus``."""
    planner, _, path = load_domain_planner(name, checkpoint, torus)
    return planner, {"model": name, "config": planner.config, "checkpoint": in_repo(path),
                     "sha256": weights_sha256(path)}


def in_repo(path: Path) -> str:
    """``path`` relative to the repository when inside it (so a record holds on any clone),
    else as given."""
    try:
        return Path(path).resolve().relative_to(REPO).as_posix()
    except ValueError:
        return str(path)


def recorded_planner(info: dict) -> tuple[GridPlanner, dict]:
    """The planner file a mapper's record names (a relative path is the repository's, or the
    shipped folder's: ``locate``), checked to be the one it was trained through (its SHA-256)."""
    rec = info["planner"]
    path = Path(rec["checkpoint"])
    if not path.is_absolute():
        path = REPO / path if (REPO / path).with_suffix(".json").exists() else locate(path)
    planner, pinfo = load_planner(rec["model"], path, torus=KINDS[info["kind"]] is ArmMapper)
    if pinfo["sha256"] != rec["sha256"]:
        raise CheckpointError(f"{rec['checkpoint']}: not the planner this mapper was trained "
                              f"through (SHA-256 {pinfo['sha256'][:12]}, recorded "
                              f"{rec['sha256'][:12]})")
    return planner, pinfo


def repoint_planner(moved: str | Path, folder: str | Path) -> list[Path]:
    """Point every mapper record in ``folder`` that planned through the planner now at
    ``moved`` (same SHA-256) at its new place; returns the records rewritten."""
    sha, where, changed = weights_sha256(moved), in_repo(stem(moved)), []
    for path in sorted(Path(folder).glob("*.json")):
        info = json.loads(path.read_text())
        rec = info.get("planner")
        if isinstance(rec, dict) and rec.get("sha256") == sha and rec["checkpoint"] != where:
            rec["checkpoint"] = where
            text = json.dumps(info, indent=2)
            atomic_write(path, lambda t, text=text: Path(t).write_text(text))
            changed.append(path)
    return changed


Mapper = NavMapper | ArmMapper


def e2e_tensors(mapper: Mapper, planner: GridPlanner) -> dict[str, torch.Tensor]:
    """Both modules' weights, prefixed ``mapper.`` / ``planner.`` (checkpoints, resume)."""
    return {f"mapper.{k}": v for k, v in mapper.state_dict().items()} | \
        {f"planner.{k}": v for k, v in planner.state_dict().items()}


def load_e2e_tensors(mapper: Mapper, planner: GridPlanner, tensors: dict) -> None:
    """The inverse of ``e2e_tensors`` (other keys, e.g. an optimiser's, are ignored)."""
    mapper.load_state_dict({k[7:]: v for k, v in tensors.items() if k.startswith("mapper.")})
    planner.load_state_dict({k[8:]: v for k, v in tensors.items() if k.startswith("planner.")})


def kind_of(mapper: Mapper) -> str:
    """The checkpoint kind (``KINDS``) that holds this mapper."""
    return next(k for k, v in KINDS.items() if type(mapper) is v)


def save_e2e(path: str | Path, mapper: Mapper, planner: GridPlanner, info: dict) -> None:
    kind = kind_of(mapper)
    write_pair(path, e2e_tensors(mapper, planner),
               {"kind": kind, "mapper": mapper.config, **info})


def load_e2e(path: str | Path, map_location: str = "cpu",
             kind: str | None = None) -> tuple[Mapper, GridPlanner, dict]:
    """An ``e2e.train`` checkpoint's mapper and planner (eval mode) and its record;
    ``kind`` (``e2e_nav`` / ``e2e_manip``) refuses the other domain's."""
    tensors, info = read_pair(path)
    weights = locate(path).with_suffix(".safetensors")
    if info.get("kind") not in KINDS:
        raise CheckpointError(f"{weights}: not an end-to-end checkpoint (kind "
                              f"{info.get('kind')!r}; planner checkpoints load with "
                              "planners.evaluate)")
    if kind is not None and info["kind"] != kind:
        raise CheckpointError(f"{weights}: a {info['kind']} checkpoint, not {kind} (navigation "
                              "takes rendered folders, manipulation a planner .npz)")
    p = info["planner"]
    if p.get("model") not in MODELS:
        raise CheckpointError(f"{weights}: unknown planner '{p.get('model')}'")
    mapper = KINDS[info["kind"]](**info["mapper"])
    planner = MODELS[p["model"]](**p["config"])
    try:
        load_e2e_tensors(mapper, planner, tensors)
    except RuntimeError as e:
        raise CheckpointError(f"{weights}: weights do not fit the settings in its JSON: "
                              f"{str(e).splitlines()[0]}") from e
    return mapper.to(map_location).eval(), planner.to(map_location).eval(), info
