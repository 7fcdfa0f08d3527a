"""Build hook: the wheel carries the shipped planner checkpoints as package data.

The planners that ``planners.plan``, ``planners.evaluate`` and the anytime agent load by name
(``checkpoints/{spt,gppn,vin}_*``: a few MB) go into ``planners/shipped/`` of the built
package, so an installed ``planners`` plans with them from any folder. In a checkout (and an
editable install) they are read from ``checkpoints/`` itself; the mappers stay there.
Everything else is in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PLANNER_CHECKPOINTS = ("spt_*", "gppn_*", "vin_*")


def shipped_planners() -> list[Path]:
    """The shipped planner checkpoints' files (weights and JSON), sorted."""
    return sorted(p for pattern in PLANNER_CHECKPOINTS for suffix in (".safetensors", ".json")
                  for p in (HERE / "checkpoints").glob(pattern + suffix))


class BuildWithCheckpoints(build_py):
    def run(self):
        super().run()
        out = Path(self.build_lib) / "planners" / "shipped"
        out.mkdir(parents=True, exist_ok=True)
        for path in shipped_planners():
            shutil.copyfile(path, out / path.name)


setup(cmdclass={"build_py": BuildWithCheckpoints})
