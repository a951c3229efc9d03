#!/usr/bin/env bash
# Stage 1 as the paper defines it (issue "HFPLP as the paper defines it"): rough-terrain curriculum,
# no random forces, DreamWaQ's full reward set, and for HFPLP the joint-tracking term at -0.2 with the
# feed-forward torque's stance offset and the term on the policy's mean action (the best candidates
# of the 2026-12-15 stance sweep, docs/training.md), and action_rate and smoothness on the mean action
# (2026-12-20: on the sampled one the run finds no reward signal). The joint randomization of the
# stage-1 tasks is on. Each run resumes itself when its folder exists, so calls of a few minutes add up.
#
# Usage: tools/experiments/stage1_paper.sh OUT_DIR [hfplp|dreamwaq ...]
#   (env: SEEDS="1 2" ENVS=4096 MAXIT=3000 MINUTES=8 TRAIN=hfplp-train EXTRA="...")
set -euo pipefail
OUT=${1:?usage: stage1_paper.sh OUT_DIR [TASK ...]}; shift
TASKS=${*:-"hfplp dreamwaq"}
SEEDS=${SEEDS:-"1 2"}; ENVS=${ENVS:-4096}; MAXIT=${MAXIT:-3000}; MINUTES=${MINUTES:-8}
TRAIN=${TRAIN:-hfplp-train}; EXTRA=${EXTRA:-}
mkdir -p "$OUT"
. "$(dirname "$0")/paper_protocol.sh"
for task in $TASKS; do
  for seed in $SEEDS; do
    # shellcheck disable=SC2046
    train_run "$OUT/${task}_paper_s$seed.log" "$OUT/logs/$task" "paper_s$seed" \
      --task "$task" --num-envs "$ENVS" --seed "$seed" --run-name "paper_s$seed" --logdir "$OUT/logs" \
      --set env.disturbance.enabled=false --set env.sim.capture_env_step=true --set train.save_interval=100 \
      $(paper_args "$task") &
  done
done
wait
