"""End to end: mappers learned through a frozen planner, and the agent that uses them.

One folder a job: ``e2e.nav`` (navigation mapping), ``e2e.arm`` (manipulation mapping),
``e2e.anytime`` (the anytime agent). ``e2e.common`` is what they share; ``e2e.model`` saves
and loads a mapper with its planner for either domain. The commands sit here:
``render_dataset``, ``train`` (the training loop both domains use), ``evaluate``,
``anytime_eval``, ``report`` and ``benchmark``.
"""

# before anything here imports torch: how long its OpenMP threads spin (planners/openmp.py)
import planners  # noqa: F401
