# The two commands of the README: `make demo` (set up, then the five-minute demo) and
# `make test` (set up, then the quick tests). Both create or reuse .venv. `make test-all` adds
# the slow tests (CI runs it); `make demo-full` is the long demo of every part.
PY := .venv/bin/python
DEMO := runs/demo-full

.PHONY: setup demo demo-full test test-all

setup:
	@bash scripts/setup.sh

demo: setup
	$(PY) scripts/demo.py

test: setup
	$(PY) -m pytest -m "not slow"

test-all: setup
	$(PY) -m pytest

demo-full: setup
	$(PY) -m planners.make_dataset --domain nav --size 15 --count 5000 --seed 1 \
		--out $(DEMO)/nav15_test.npz --preview $(DEMO)/nav15.png
	$(PY) -m planners.make_dataset --domain nav --size 15 --count 5000 --seed 2 \
		--obstacles 15 20 --out $(DEMO)/nav15_more_obstacles.npz
	$(PY) -m planners.make_dataset --domain manip --size 18 --count 5000 --seed 3 \
		--out $(DEMO)/manip18_test.npz --preview $(DEMO)/manip18.png
	$(PY) -m planners.make_dataset --domain real --size 15 --count 5000 --seed 4 \
		--source planners/real_maps --out $(DEMO)/real15_test.npz --preview $(DEMO)/real15.png
	for set in nav15_test nav15_more_obstacles manip18_test real15_test; do \
		$(PY) -m planners.evaluate --planner dijkstra --data $(DEMO)/$$set.npz \
			--json $(DEMO)/dijkstra_$$set.json || exit 1; \
	done
	$(PY) -m planners.benchmark --json $(DEMO)/benchmark.json
	# plan on a building map: the exact BFS, then the shipped SPT through the windowed planner
	for planner in bfs spt; do \
		$(PY) -m planners.plan planners/real_maps/s3dis_area_3/area_3.yaml --start 3.0 7.7 \
			--goal 20.0 0.0 --planner $$planner --out $(DEMO)/plan_$$planner.png \
			--json $(DEMO)/plan_$$planner.json || exit 1; \
	done
	for scene in small_house bookstore cafe clearpath_office; do \
		$(PY) -m scenes.slice scenes/$$scene/scene.glb --out $(DEMO)/slices/$$scene.npz \
			--png $(DEMO)/slices/$$scene.png || exit 1; \
	done
	$(PY) -m renderers.sheet scenes/train/small_house/scene.glb --out $(DEMO)/small_house_views.png
	$(PY) -m e2e.render_dataset scenes/train/small_house --out $(DEMO)/rendered --maps-per-scene 100
	$(PY) -m scenes.generate --count 3 --seed 0 --out $(DEMO)/generated
	$(PY) -m e2e.render_dataset $(DEMO)/generated --out $(DEMO)/rendered_generated \
		--maps-per-scene 20 --image-size 64 --workers 2
	# end to end: baselines on the small house, then a minute of mapper training through
	# the frozen shipped SPT (two generated scenes; the third validates)
	$(PY) -m e2e.evaluate --baseline oracle --data $(DEMO)/rendered --json $(DEMO)/e2e_oracle.json
	$(PY) -m e2e.evaluate --baseline trivial --data $(DEMO)/rendered --json $(DEMO)/e2e_trivial.json
	# the Classical pipeline (depth -> open3d points -> map -> BFS) on rendered depth, and on
	# the shipped depth network's (the small house is one of its training scenes)
	$(PY) -m e2e.nav.depth render $(DEMO)/rendered --out $(DEMO)/depth --cells 100000
	$(PY) -m e2e.evaluate --baseline classical-rendered --depth-data $(DEMO)/depth \
		--data $(DEMO)/rendered --json $(DEMO)/e2e_classical_rendered.json
	$(PY) -m e2e.evaluate --baseline classical --depth-checkpoint checkpoints/depth_nav64 \
		--data $(DEMO)/rendered --json $(DEMO)/e2e_classical.json
	# the shipped navigation mapper (views -> map, through the frozen SPT) on the held-out
	# cafe (never trained or selected on), beside the trivial map on the same crops
	$(PY) -m e2e.render_dataset scenes/test/cafe --out $(DEMO)/rendered_cafe --maps-per-scene 100 \
		--seed 7
	$(PY) -m e2e.evaluate --checkpoint checkpoints/e2e_spt_nav15 --data $(DEMO)/rendered_cafe \
		--bf16 --json $(DEMO)/e2e_spt_nav15_cafe.json
	$(PY) -m e2e.evaluate --baseline trivial --data $(DEMO)/rendered_cafe \
		--json $(DEMO)/e2e_trivial_cafe.json
	mkdir -p $(DEMO)/e2e_split/train $(DEMO)/e2e_split/val
	ln -sfn ../../rendered_generated/generated_0000 $(DEMO)/e2e_split/train/generated_0000
	ln -sfn ../../rendered_generated/generated_0001 $(DEMO)/e2e_split/train/generated_0001
	ln -sfn ../../rendered_generated/generated_0002 $(DEMO)/e2e_split/val/generated_0002
	$(PY) -m e2e.train --planner spt --freeze --recipe none --data $(DEMO)/e2e_split/train \
		--val $(DEMO)/e2e_split/val --image-size 64 --epochs 2 --crops-per-step 8 \
		--unseen obstacle --init-logit -3 --val-every 5 --max-minutes 1 \
		--out $(DEMO)/e2e_spt_demo --run-dir $(DEMO)/e2e_spt_demo_run
	$(PY) -m e2e.evaluate --baseline trivial --data $(DEMO)/e2e_split/val
	# end to end, manipulation: 30 steps of the arm's mapper (workspace image -> configuration
	# space) through the frozen shipped SPT, with the logit bound; the all-free map for scale
	$(PY) -m planners.make_dataset --domain manip --size 18 --count 300 --seed 5 \
		--out $(DEMO)/manip18_val.npz
	$(PY) -m e2e.evaluate --baseline free --data $(DEMO)/manip18_val.npz \
		--json $(DEMO)/e2e_manip_free.json
	$(PY) -m e2e.train --planner spt --freeze --recipe none --data $(DEMO)/manip18_test.npz \
		--val $(DEMO)/manip18_val.npz --max-train-maps 1920 --epochs 0.5 --val-every 10 \
		--logit-penalty 10 --logit-margin 1.4 --logit-margin-final 4 --no-bf16 --max-minutes 2 \
		--out $(DEMO)/e2e_spt_manip_demo --run-dir $(DEMO)/e2e_spt_manip_demo_run
	$(PY) -m e2e.evaluate --checkpoint $(DEMO)/e2e_spt_manip_demo --data $(DEMO)/manip18_val.npz \
		--json $(DEMO)/e2e_manip_demo.json
	# the shipped polar mapper (12 test-time views) and the classical geometric map, 100 maps
	$(PY) -m e2e.evaluate --checkpoint checkpoints/e2e_spt_manip18_polar \
		--data $(DEMO)/manip18_val.npz --max-maps 100 --json $(DEMO)/e2e_manip_polar.json
	$(PY) -m e2e.evaluate --baseline geometric --data $(DEMO)/manip18_val.npz --max-maps 100 \
		--json $(DEMO)/e2e_manip_geometric.json
	# anytime navigation: the shipped SPT trained on Fast Marching distances, and exact Fast
	# Marching, drive a point agent through the cafe on partial maps (120 moves; GIF + plot)
	$(PY) -m e2e.anytime_eval --scenes scenes/test/cafe --episodes 4 --planner spt fmm fmm-true \
		--out-dir $(DEMO)/anytime
