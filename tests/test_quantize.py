"""int8 inference for the navigation mapper's trunk (e2e.nav.quantize)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import REPO

from e2e.model import load_e2e
from e2e.nav import quantize
from e2e.nav.mapper import NavMapper
from planners.checkpoints import CheckpointError

torch.set_num_threads(1)
SHIPPED = REPO / "checkpoints" / "e2e_spt_nav15"


def smooth_images(n: int, size: int, seed: int) -> torch.Tensor:
    """uint8 images with structure (upsampled noise), not white noise."""
    g = torch.Generator().manual_seed(seed)
    low = torch.rand(n, 3, size // 4, size // 4, generator=g)
    img = torch.nn.functional.interpolate(low, size=(size, size), mode="bilinear")
    return (img * 255).round().to(torch.uint8).permute(0, 2, 3, 1).contiguous()


@pytest.fixture(scope="module")
def mapper():
    torch.manual_seed(0)
    m = NavMapper(32, norm="frozen").eval()
    with torch.no_grad():  # BatchNorm statistics that keep activations in a sane range
        for mod in m.trunk.modules():
            if isinstance(mod, torch.nn.BatchNorm2d):
                mod.running_var.fill_(4.0)
    return m


def test_int8_trunk_is_quantised_and_close_to_fp32(mapper):
    record = quantize.calibrate(mapper, smooth_images(64, 32, 0))
    assert record["views"] == 64 and len(record["ranges"]) > 20
    qt = quantize.int8_trunk(mapper, record)
    kinds = {type(m).__module__ for m in qt.modules()}
    assert any("quantized" in k for k in kinds), kinds  # int8 convolutions, not fp32 ones
    images = smooth_images(32, 32, 1)  # other images than the calibration's
    ref = mapper.encode(images, 16)
    mapper.int8 = qt
    try:
        out = mapper.encode(images, 16)
    finally:
        mapper.int8 = None
    assert not torch.equal(out, ref)  # it did run the other trunk
    err = (out - ref).norm() / ref.norm()
    assert err < 0.1, float(err)
    assert np.corrcoef(out.numpy(), ref.numpy())[0, 1] > 0.99


def test_record_rebuilds_the_same_trunk_through_json(mapper):
    record = quantize.calibrate(mapper, smooth_images(32, 32, 2))
    again = json.loads(json.dumps(record))
    images = smooth_images(8, 32, 3)
    from e2e.nav.mapper import normalise

    x = normalise(images, mapper.mean, mapper.std, mapper.cfg.norm)
    a = quantize.int8_trunk(mapper, record)(x)
    b = quantize.int8_trunk(mapper, again)(x)
    assert torch.equal(a, b)
    with pytest.raises(ValueError, match="px views"):
        quantize.int8_trunk(NavMapper(64, norm="frozen").eval(), record)
    broken = {**record, "ranges": dict(list(record["ranges"].items())[1:])}
    with pytest.raises(ValueError, match="do not match"):
        quantize.int8_trunk(mapper, broken)


def test_group_norm_and_unknown_engines_are_refused():
    with pytest.raises(ValueError, match="norm is 'group'"):
        quantize.calibrate(NavMapper(32, norm="group").eval(), smooth_images(4, 32, 0))
    with pytest.raises(ValueError, match="not in this torch"):
        quantize.engine("no-such-engine")


def test_shipped_int8_record_belongs_to_the_shipped_weights(tmp_path):
    mapper, _, _ = load_e2e(SHIPPED)
    record = quantize.load_int8(mapper, SHIPPED)
    assert mapper.int8 is not None and record["engine"] in quantize.ENGINES
    # measured on training scenes only: none of validation's or the held-out test's
    _, _, info = load_e2e(SHIPPED)
    assert set(record["scenes"]) <= set(info["data"]["scenes"])
    wrong = tmp_path / "wrong.int8.json"
    wrong.write_text(json.dumps({**record, "checkpoint_sha256": "0" * 64}))
    with pytest.raises(CheckpointError, match="other weights"):
        quantize.load_int8(mapper, SHIPPED, wrong)
    with pytest.raises(CheckpointError, match="e2e.nav.quantize"):
        quantize.load_int8(mapper, SHIPPED, tmp_path / "none.int8.json")
    (tmp_path / "bad.int8.json").write_text("{")
    with pytest.raises(CheckpointError, match="not an int8 calibration"):
        quantize.load_int8(mapper, SHIPPED, tmp_path / "bad.int8.json")


def test_evaluate_refuses_int8_without_a_navigation_checkpoint(tmp_path, capsys):
    from e2e import evaluate

    assert evaluate.main(["--baseline", "trivial", "--int8", "--data", str(tmp_path)]) == 2
    assert "--int8 is for a navigation --checkpoint" in capsys.readouterr().err
