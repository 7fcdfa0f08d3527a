"""Choose the Classical baseline's settings on the validation scenes (never the test ones):
every --min-points for each --max-range, one depth prediction and one point cloud per scene
and range. Usage: python experiments/select_classical.py CHECKPOINT [VAL_DIR] [OUT.json]
[MIN_POINTS,...] [MAX_RANGE,...]; rows already in OUT.json are kept and not rerun."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from e2e.nav.classical import ClassicalMapper, ExactPlanner  # noqa: E402
from e2e.nav.dataset import RenderedScenes  # noqa: E402
from e2e.nav.depth import load_depthnet  # noqa: E402
from e2e.nav.scoring import evaluate_scenes  # noqa: E402

MIN_POINTS = [int(x) for x in (sys.argv[4] if len(sys.argv) > 4 else "16,64,256,1024").split(",")]
MAX_RANGE = [float(x) for x in (sys.argv[5] if len(sys.argv) > 5 else "1,1.5,2,3").split(",")]
VAL_MAPS = 60  # crops per validation scene, as the mapper runs validate

ck = sys.argv[1]
val = sys.argv[2] if len(sys.argv) > 2 else "data/e2e/val"
out = Path(sys.argv[3] if len(sys.argv) > 3 else "results/e2e/classical_selection.json")
net, _ = load_depthnet(ck)
data = RenderedScenes(val, image_size=net.cfg.image_size, cache_gb=4.0)
rows = json.loads(out.read_text())["rows"] if out.exists() else []
for r in MAX_RANGE:
    mapper = ClassicalMapper(net, max_range=r)
    for k in MIN_POINTS:
        if any(x["max_range"] == r and x["min_points"] == k for x in rows):
            continue
        mapper.min_points = k
        res = evaluate_scenes(mapper, ExactPlanner(), data, VAL_MAPS)
        rows.append({"max_range": r, "min_points": k, "map_accuracy": res["map_accuracy"],
                     "plan_accuracy": res["plan_accuracy"], "mse": res["mse"]})
        print(json.dumps(rows[-1]), flush=True)
# the validation loss, as the mappers are kept on (e2e.train --select mse): plan accuracy
# alone would pick the largest threshold, the trivial map, as it hardly sees missed walls
best = min(rows, key=lambda x: x["mse"])
out.write_text(json.dumps({"checkpoint": ck, "val": val, "val_maps": VAL_MAPS, "rows": rows,
                           "selected_on": "validation mse", "best": best}, indent=2))
print("best", best)
