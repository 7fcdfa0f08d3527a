"""The anytime agent (``agent``): a point agent that plans on the map it has seen so far,
through a windowed planner; ``python -m e2e.anytime_eval`` runs its episodes."""
