#!/usr/bin/env bash
# End-to-end navigation mapper runs (data: scripts/e2e_data.sh). Rerun a line to resume it.
# Usage: bash scripts/train_e2e.sh NAME. Data: runs up to _64c used level views (data/e2e of
# format 2, kept as data/e2e_level); _64p on use the 30-degree views of render_dataset 3.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
common=(--recipe none --data $D/train --val $D/val --image-size 64 --crops-per-step 32 --slack 3
        --lr 5e-4 --val-every 100 --val-maps 40 --seed 0)
# the frozen-BatchNorm runs (_64k on): flip labels, thresholded maps, depth trunk, 0.3 epoch
frozen=(--lr 1e-4 --epochs 0.3 --norm frozen --estimator flip --flips 16 --flip-rule label
        --no-flip-balance --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4
        --val-every 25 --val-maps 30 --init-trunk checkpoints/depth_nav64)
case ${1:?name} in
    e2e_spt_nav15_64)  # SPT frozen, 64 px views, 1 epoch (704 steps)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --epochs 1 --threads ${THREADS:-2} \
            --out runs/cand/e2e_spt_nav15_64 --run-dir runs/e2e_spt_nav15_64 ;;
    e2e_spt_nav15_64b)  # as _64 with the logit bound (the _64 run collapsed to "all free" by
        # step 100: every logit near -15, no gradient left) and lr 2e-4
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 1 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64b --run-dir runs/e2e_spt_nav15_64b ;;
    e2e_spt_nav15_64c)  # cells no navigable neighbour faces are obstacles (--unseen obstacle),
        # the last layer starts at p = 0.05 (--init-logit -3), so the first map is the trivial one
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.75 \
            --unseen obstacle --init-logit -3 --logit-margin 4 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64c --run-dir runs/e2e_spt_nav15_64c ;;
    e2e_spt_nav15_64p)  # as _64c on views rendered 30 degrees down (render_dataset's default
        # since e2e.nav.visibility showed a level camera misses 20-50% of the obstacles in front)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.5 \
            --unseen obstacle --init-logit -3 --logit-margin 4 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64p --run-dir runs/e2e_spt_nav15_64p ;;
    e2e_spt_nav15_64q)  # the paper's rule for unseen cells (the all-zero view's prediction)
        # with the logit bound, as _64b, on the pitched views
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.5 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64q --run-dir runs/e2e_spt_nav15_64q ;;
    e2e_spt_nav15_64r)  # as _64p (which peaked at step 100 of 352, then fell below the
        # trivial map) at a quarter of its learning rate, validated every 50 steps
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 5e-5 --epochs 0.3 \
            --unseen obstacle --init-logit -3 --logit-margin 4 --val-every 50 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64r --run-dir runs/e2e_spt_nav15_64r ;;
    e2e_spt_nav15_64s)  # as _64p with a binary planner input (--binary: the map thresholded
        # at 0.5, straight-through gradient): _64p and _64q lowered the validation loss with
        # in-between map values (~0.5 everywhere) that the planner never saw in training,
        # while map accuracy fell; 0.4 epoch (282 steps: 10-12 s a step on one thread beside
        # another job), validated on 60 crops per scene every 25 steps up to step 60 (where it
        # was stopped for _64t, then resumed), every 50 after
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.4 --binary \
            --unseen obstacle --init-logit -3 --logit-margin 4 --val-every 50 --val-maps 60 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64s --run-dir runs/e2e_spt_nav15_64s ;;
    e2e_spt_nav15_64t)  # _64s's logits fell together to about -4 in 60 steps (no view
        # crossed 0.5: the trivial map at steps 25 and 50; stopped): back to _64p's soft
        # maps in training, which learnt walls by step 100, but validated, selected and
        # shipped on the thresholded map (--eval-binary); 0.3 epoch, every 25 steps
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.3 --eval-binary \
            --unseen obstacle --init-logit -3 --logit-margin 4 --val-every 25 --val-maps 60 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64t --run-dir runs/e2e_spt_nav15_64t ;;
    e2e_spt_nav15_64d)  # as _64p, the trunk started from the depth network
        # (bash scripts/train_depth.sh; trained on RGB-D renders of the training scenes, no maps):
        # the runs above point at a trunk from scratch whose features cannot tell views apart;
        # kept on the validation loss (--select mse; stopped at step 60 and resumed with it:
        # plan accuracy had kept step 25, the trivial map, over step 50's better map and loss)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.3 --select mse \
            --unseen obstacle --init-logit -3 --logit-margin 4 --val-every 25 --val-maps 60 \
            --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64d --run-dir runs/e2e_spt_nav15_64d ;;
    e2e_spt_nav15_64e)  # as _64s (binary planner input, which stayed at the trivial map from
        # scratch), the trunk started from the depth network: the trivial map at steps 25 and
        # 50 again (stopped at 50)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.3 --binary \
            --unseen obstacle --init-logit -3 --logit-margin 4 --val-every 25 --val-maps 60 \
            --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64e --run-dir runs/e2e_spt_nav15_64e ;;
    e2e_spt_nav15_64f)  # _64d's map peaked at step 50 (89.8% against the trivial 83.4) and
        # then, as _64p's, fell while the loss still fell (in-between values the planner never
        # saw: 81.5% at step 100, the lowest loss; stopped at about 110): validated, kept and
        # shipped on the thresholded map (--eval-binary), whose loss such values cannot lower,
        # at half the learning rate, validated every 10 steps on 30 crops per scene
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 1e-4 --epochs 0.15 \
            --select mse --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
            --val-every 10 --val-maps 30 --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64f --run-dir runs/e2e_spt_nav15_64f ;;
    e2e_spt_nav15_64g)  # as _64f at _64d's learning rate (2e-4): _64f's thresholded map was
        # still the trivial one at step 50
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.15 \
            --select mse --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
            --val-every 10 --val-maps 30 --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64g --run-dir runs/e2e_spt_nav15_64g ;;
    e2e_spt_nav15_64h)  # as _64g with the depth trunk's weights fixed (--trunk-lr 0: only
        # the head learns; BatchNorm statistics still follow the views): _64g's maps swung
        # from 92% to 68% between validations
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.15 \
            --select mse --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
            --val-every 10 --val-maps 30 --init-trunk checkpoints/depth_nav64 --trunk-lr 0 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64h --run-dir runs/e2e_spt_nav15_64h ;;
    e2e_spt_nav15_64i)  # the flip estimator's label rule (e2e.nav.flips): the planner, fed the
        # thresholded map (from the trivial one: --init-logit -3), says for 16 faced cells per
        # crop whether an obstacle there lowers the loss, and the mapper learns those signs by
        # cross-entropy; unbalanced (--no-flip-balance), since at the trivial map 83% of the
        # true obstacles' flips lower the loss and 15% of the free cells' do
        # (experiments/nav_loss_landscape.py): calibrated, they already split at 0.5. Depth trunk
        # as _64d-_64h, kept on the thresholded map's validation loss
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 2e-4 --epochs 0.3 \
            --estimator flip --flips 16 --flip-rule label --no-flip-balance \
            --select mse --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
            --val-every 25 --val-maps 30 --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64i --run-dir runs/e2e_spt_nav15_64i ;;
    e2e_spt_nav15_64j)  # as _64i at half the learning rate, 0.15 epoch: _64i's map rose to
        # 89.4% at step 50, then swung (73.5 at 75, 83.2 at 100) as the soft runs' did
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --lr 1e-4 --epochs 0.15 \
            --estimator flip --flips 16 --flip-rule label --no-flip-balance \
            --select mse --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
            --val-every 25 --val-maps 30 --init-trunk checkpoints/depth_nav64 \
            --threads ${THREADS:-2} --out runs/cand/e2e_spt_nav15_64j --run-dir runs/e2e_spt_nav15_64j ;;
    e2e_spt_nav15_64k)  # as _64j with BatchNorm held on the depth trunk's statistics (--norm
        # frozen), 0.3 epoch: in training each BatchNorm layer normalised by the statistics of
        # one scene window's views and the running statistics validation uses followed the last
        # few scenes, so the validated function was not the trained one (a likely cause of the
        # swings between validations); frozen, the two are the same and the encode-once
        # gradient is exact
        $PY -m e2e.train --planner spt --freeze "${common[@]}" "${frozen[@]}" --select mse \
            --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_64l|e2e_vin_nav15_64l|e2e_gppn_nav15_64l)  # as _64k with the "obstacle
        # helps" labels at half weight (--flip-pos-weight 0.5: an obstacle is called on odds
        # above 2), kept on validation plan accuracy: _64k's maps held at 93-94% from step 125
        # on (no swing once BatchNorm was frozen) while its plan accuracy fell from 97.37 (step
        # 125) to 94.8-95.4 as the loss kept falling, i.e. false obstacles that close paths.
        # The shipped recipe; _vin / _gppn: the same through the frozen shipped VIN / GPPN
        # (the paper's e2e baselines)
        # (GPPN's and VIN's: the first release's, checkpoints/archive/v1/, since the race's were shipped)
        p=${1#e2e_}; p=${p%%_*} through=()
        [[ $p != spt ]] && through=(--planner-checkpoint checkpoints/archive/v1/${p}_nav15)
        $PY -m e2e.train --planner $p --freeze "${common[@]}" "${frozen[@]}" "${through[@]}" \
            --flip-pos-weight 0.5 --select plan_accuracy \
            --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_64m)  # _64k again (the same seed, steps and weights), kept on validation
        # plan accuracy rather than loss: _64k's step 125 (93.56 / 97.37) was not kept
        $PY -m e2e.train --planner spt --freeze "${common[@]}" "${frozen[@]}" \
            --select plan_accuracy --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_128l)  # the shipped recipe (_64l) at the paper's 128 px, the trunk from the
        # 128 px depth network (bash scripts/train_depth.sh train128): is 64 px as good?
        $PY -m e2e.train --planner spt --freeze "${common[@]}" "${frozen[@]}" \
            --flip-pos-weight 0.5 --select plan_accuracy \
            --image-size 128 --init-trunk checkpoints/depth_nav128 \
            --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_128v)  # _128l on the same training crops rendered with each scene's light
        # strengths drawn at random (bash scripts/e2e_data.sh train_light; render_dataset
        # --light-jitter 1.7): does light variety in training help on the held-out light?
        $PY -m e2e.train --planner spt --freeze "${common[@]}" "${frozen[@]}" \
            --flip-pos-weight 0.5 --select plan_accuracy --data $D/train_light \
            --image-size 128 --init-trunk checkpoints/depth_nav128 \
            --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_128w|e2e_spt_nav15_64w|e2e_vin_nav15_64w|e2e_gppn_nav15_64w)  # wider
        # training variety: the shipped recipe (_128l / _64l) on the training scenes plus
        # train_wide (bash scripts/e2e_data.sh train_wide: 24 more generated scenes, 12 of them
        # floorless, so their views show the floor render_dataset draws), 0.2 epoch of the
        # 34,500 crops (216 steps, the shipped runs' 6,750 crops), through the same frozen
        # planners as the shipped mappers (checkpoints/archive/v1)
        p=${1#e2e_}; p=${p%%_*}
        size=${1##*_}; size=${size%w}
        $PY -m e2e.train --planner $p --freeze "${common[@]}" "${frozen[@]}" \
            --flip-pos-weight 0.5 --select plan_accuracy --data $D/train $D/train_wide \
            --epochs 0.2 --image-size $size --init-trunk checkpoints/depth_nav$size \
            --planner-checkpoint checkpoints/archive/v1/${p}_nav15 \
            --threads ${THREADS:-1} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_64wf)  # _64w with public furniture (bash scripts/e2e_data.sh
        # train_furnished: 24 more generated scenes, each furniture / clutter box a Gazebo
        # model with probability 0.6): 0.15 epoch of the 46,500 crops (218 steps, as _64w)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" "${frozen[@]}" \
            --flip-pos-weight 0.5 --select plan_accuracy \
            --data $D/train $D/train_wide $D/train_furnished --epochs 0.15 --image-size 64 \
            --init-trunk checkpoints/depth_nav64 --planner-checkpoint checkpoints/archive/v1/spt_nav15 \
            --threads ${THREADS:-1} --out runs/cand/$1 --run-dir runs/$1 ;;
    e2e_spt_nav15_64soft|e2e_spt_nav15_64soft_ft)  # the fine-tuning ablation: the flip
        # estimator plans without gradient, so both use the loss's gradient through the soft
        # map (--estimator soft), with the frozen planner (_64soft) or the planner trained
        # jointly at the same learning rate (_ft); frozen BatchNorm, depth trunk, 0.15 epoch
        freeze=--freeze; [[ $1 == *_ft ]] && freeze=
        $PY -m e2e.train --planner spt $freeze "${common[@]}" "${frozen[@]}" --estimator soft \
            --epochs 0.15 --select plan_accuracy \
            --threads ${THREADS:-2} --out runs/cand/$1 --run-dir runs/$1 ;;
    *) echo "unknown run $1" >&2; exit 2 ;;
esac
