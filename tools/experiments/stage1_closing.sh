#!/usr/bin/env bash
# The closing phase of stage 1 as the paper defines it: HFPLP, once its stage-1 run (stage1_paper.sh) walks,
# fine-tuned with the paper's own charge of the terms the main phase charges on the mean action:
# action_rate, smoothness and joint tracking on the applied (sampled) action. On the mean action the young
# policy learns (docs/training.md, 2026-12-20 morning and midday); once it walks the sampled charge no longer
# closes the reward clip (2026-12-20 midday, CPU), so the protocol ends on the paper's setting.
# Runs <date>_<NAME>_s<seed> (NAME default closing) in OUT_DIR/logs/hfplp/, from the newest checkpoint of
# <date>_paper_s<seed>; each resumes itself when its folder exists. An arm of the closing phase (EXTRA settings) takes
# a NAME of its own, so it neither resumes nor overwrites the plain closing runs.
# The actor starts at LR, the learning rate where the stage-1 runs' adaptive schedule ended (1.7e-4, both HFPLP
# seeds), not at the config's 1e-3: at 1e-3 the first actor updates after a critic warm-up undid the walk on the GPU
# (fall rate 0.3 -> 0.98 in four iterations, terrain level 1.85 -> 0.86; docs/training.md, 2026-12-21 night).
#
# Usage: tools/experiments/stage1_closing.sh OUT_DIR   (env: SEEDS="1 2" ENVS=4096 ITERS=300 MINUTES=8
#        TRAIN=hfplp-train EXTRA="..." WARMUP=20 LR=1.7e-4 NAME=closing)
set -euo pipefail
OUT=${1:?usage: stage1_closing.sh OUT_DIR}
SEEDS=${SEEDS:-"1 2"}; ENVS=${ENVS:-4096}; ITERS=${ITERS:-300}; MINUTES=${MINUTES:-8}; LR=${LR:-1.7e-4}
TRAIN=${TRAIN:-hfplp-train}; EXTRA=${EXTRA:-}; NAME=${NAME:-closing}
[[ $NAME =~ ^[A-Za-z0-9_]+$ ]] || { echo "stage1_closing.sh: NAME must be letters, digits and _, got '$NAME'" >&2; exit 2; }
. "$(dirname "$0")/paper_protocol.sh"
SAMPLED='--set env.rewards.action_terms_target="sampled" --set env.rewards.joint_tracking_target="sampled"'
MAXIT=$ITERS
for seed in $SEEDS; do
  [ -n "$(find_run "$OUT/logs/hfplp" "paper_s$seed")" ] \
    || { echo "stage1_closing.sh: no stage-1 run $OUT/logs/hfplp/*_paper_s$seed to close" >&2; exit 2; }
done
for seed in $SEEDS; do
  # shellcheck disable=SC2046,SC2086
  train_run "$OUT/hfplp_${NAME}_s$seed.log" "$OUT/logs/hfplp" "${NAME}_s$seed" \
    --task hfplp --fine-tune "$(find_run "$OUT/logs/hfplp" "paper_s$seed")" --num-envs "$ENVS" \
    --seed "$seed" --run-name "${NAME}_s$seed" --logdir "$OUT/logs" \
    --set env.disturbance.enabled=false --set env.sim.capture_env_step=true --set train.save_interval=50 --set train.critic_warmup_iterations=$WARMUP \
    --set train.algorithm.learning_rate=$LR $(paper_args hfplp) $SAMPLED &
done
status=0
for job in $(jobs -p); do wait "$job" || status=$?; done
exit $status
