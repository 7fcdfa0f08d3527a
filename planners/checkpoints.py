"""Checkpoints: ``NAME.safetensors`` (weights) plus ``NAME.json`` (everything else).

Nothing here unpickles: weights go through safetensors, the rest through JSON. The
same two-file form holds a training run's resume state (model, optimizer, RNG).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from fileio import atomic_write, sha256
from planners.models import MODELS, GridPlanner

#: The shipped checkpoints, beside the packages (in a checkout or an editable install).
SHIPPED = Path(__file__).resolve().parents[1] / "checkpoints"
#: An installed package's copy of the shipped planner checkpoints (``setup.py`` puts them in
#: the wheel), used where ``SHIPPED`` is not there: planners work when installed.
PACKAGED = Path(__file__).resolve().parent / "shipped"
#: The variable that points elsewhere (e.g. at a clone's ``checkpoints/``, for the mappers,
#: which only a clone has).
SHIPPED_ENV = "SPT_CHECKPOINTS"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file and the problem."""


def stem(path: str | Path) -> Path:
    """``x``, ``x.json`` and ``x.safetensors`` all name the checkpoint ``x``."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in (".json", ".safetensors") else path


def shipped_dir() -> Path:
    """The folder of the shipped checkpoints: ``$SPT_CHECKPOINTS``, else ``SHIPPED`` (a
    checkout's), else the installed package's copy of the planners (``PACKAGED``)."""
    if os.environ.get(SHIPPED_ENV):
        return Path(os.environ[SHIPPED_ENV])
    return SHIPPED if SHIPPED.is_dir() or not PACKAGED.is_dir() else PACKAGED


def locate(path: str | Path) -> Path:
    """Where checkpoint ``path`` is: as given when it is there (or absolute); a relative
    ``checkpoints/...`` path (how defaults and records name the shipped files) that is not
    there from the working directory is the same name in ``shipped_dir()``."""
    s = stem(path)
    if s.is_absolute() or s.parts[:1] != ("checkpoints",) or s.with_suffix(".json").exists():
        return s
    return shipped_dir().joinpath(*s.parts[1:])


def weights_sha256(path: str | Path) -> str:
    """The SHA-256 of checkpoint ``path``'s weights file: how a record names the exact
    checkpoint it started from or planned through."""
    return sha256(locate(path).with_suffix(".safetensors"))


def write_pair(path: str | Path, tensors: dict[str, torch.Tensor], info: dict) -> None:
    """Write ``path.safetensors`` then ``path.json``, each atomically."""
    s = stem(path)
    tensors = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    atomic_write(s.with_suffix(".safetensors"), lambda t: save_file(tensors, t))
    atomic_write(s.with_suffix(".json"), lambda t: Path(t).write_text(json.dumps(info, indent=2)))


def read_pair(path: str | Path) -> tuple[dict[str, torch.Tensor], dict]:
    s = locate(path)
    weights, config = s.with_suffix(".safetensors"), s.with_suffix(".json")
    for f in (weights, config):
        if not f.exists():
            where = shipped_dir()
            hint = (f" (shipped checkpoints are looked for in {where}"
                    + ("" if where.is_dir() else ", which does not exist")
                    + f"; set {SHIPPED_ENV} to the checkpoints/ folder of a clone of the "
                    "project, or name the file)") if s.is_relative_to(where) else ""
            raise CheckpointError(f"{f}: checkpoint file not found{hint}")
    try:
        info = json.loads(config.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{config}: not a JSON checkpoint config: {e}") from e
    try:
        tensors = load_file(weights)
    except (OSError, SafetensorError, ValueError) as e:
        raise CheckpointError(f"{weights}: not a safetensors file: {e}") from e
    return tensors, info


def save_model(path: str | Path, model: GridPlanner, info: dict) -> None:
    """Save a planner's weights and ``info`` (training settings, metrics...) with its class."""
    model = getattr(model, "module", model)  # unwrap DDP
    name = next(k for k, v in MODELS.items() if type(model) is v)
    write_pair(path, model.state_dict(), {"model": name, "config": model.config, **info})


def load_model(path: str | Path, expect: str | None = None,
               map_location: str | torch.device = "cpu") -> tuple[GridPlanner, dict]:
    """Rebuild a planner from its checkpoint. ``expect`` checks the model class."""
    tensors, info = read_pair(path)
    weights = locate(path).with_suffix(".safetensors")
    name = info.get("model")
    if name not in MODELS:
        raise CheckpointError(f"{weights}: unknown model '{name}' (expected one of "
                              f"{sorted(MODELS)})")
    if expect is not None and name != expect:
        raise CheckpointError(f"{weights}: holds a {name} model, not {expect}")
    try:
        model = MODELS[name](**info.get("config", {}))
    except TypeError as e:
        raise CheckpointError(f"{weights}: bad {name} settings {info.get('config')}: {e}") from e
    try:
        model.load_state_dict(tensors)
    except RuntimeError as e:
        first = str(e).strip().splitlines()
        raise CheckpointError(f"{weights}: weights do not fit a {name} with settings "
                              f"{info.get('config')}: {' '.join(first[:3])}") from e
    return model.to(map_location), info


def load_domain_planner(name: str, checkpoint: str | Path | None = None, torus: bool = False
                        ) -> tuple[GridPlanner, dict, Path]:
    """A learned planner: ``checkpoint``, else the shipped ``checkpoints/NAME_nav15`` (bounded
    navigation maps) or, with ``torus``, ``NAME_manip18`` (wrap-around); checks that it was
    trained on maps of that kind. Returns the model, its info and the checkpoint's stem."""
    path = locate(checkpoint or shipped_dir() / f"{name}_{'manip18' if torus else 'nav15'}")
    model, info = load_model(path, expect=name)
    trained = bool(info.get("train_meta", {}).get("torus"))
    if trained != torus:
        raise CheckpointError(f"{path}.safetensors: trained on "
                              f"{'wrap-around' if trained else 'bounded'} maps; these maps are "
                              f"{'wrap-around' if torus else 'bounded'}")
    return model, info, path


def load_navigation_planner(name: str, checkpoint: str | Path | None = None
                            ) -> tuple[GridPlanner, dict, Path]:
    """A learned planner for bounded (navigation) maps: ``checkpoint``, else the shipped
    ``checkpoints/NAME_nav15``; returns the model, its info and the checkpoint's stem."""
    return load_domain_planner(name, checkpoint, torus=False)
