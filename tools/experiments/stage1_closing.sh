#!/usr/bin/env bash
# The closing phase of stage 1 as the paper defines it: HFPLP, once its stage-1 run (stage1_paper.sh) walks,
# fine-tuned with the paper's own charge of the terms the main phase charges on the mean action:
# action_rate, smoothness and joint tracking on the applied (sampled) action. On the mean action the young
# policy learns (docs/training.md, 2026-12-20 morning and midday); once it walks the sampled charge no longer
# closes the reward clip (2026-12-20 midday, CPU), so the protocol ends on the paper's setting.
# Runs <date>_closing_s<seed> in OUT_DIR/logs/hfplp/, from the newest checkpoint of <date>_paper_s<seed>;
# each resumes itself when its folder exists.
#
# Usage: tools/experiments/stage1_closing.sh OUT_DIR   (env: SEEDS="1 2" ENVS=4096 ITERS=300 MINUTES=8
#        TRAIN=hfplp-train EXTRA="...")
set -euo pipefail
OUT=${1:?usage: stage1_closing.sh OUT_DIR}
SEEDS=${SEEDS:-"1 2"}; ENVS=${ENVS:-4096}; ITERS=${ITERS:-300}; MINUTES=${MINUTES:-8}
TRAIN=${TRAIN:-hfplp-train}; EXTRA=${EXTRA:-}
. "$(dirname "$0")/paper_protocol.sh"
SAMPLED='--set env.rewards.action_terms_target="sampled" --set env.rewards.joint_tracking_target="sampled"'
for seed in $SEEDS; do
  base=$(ls -d "$OUT/logs/hfplp/"*"_paper_s$seed" 2>/dev/null | head -1 || true)
  [ -n "$base" ] || { echo "stage1_closing.sh: no stage-1 run $OUT/logs/hfplp/*_paper_s$seed to close" >&2; exit 2; }
done
for seed in $SEEDS; do
  run=$(ls -d "$OUT/logs/hfplp/"*"_closing_s$seed" 2>/dev/null | head -1 || true)
  if [ -n "$run" ]; then
    # shellcheck disable=SC2086
    $TRAIN --resume "$run" --max-iterations "$ITERS" --max-minutes "$MINUTES" --no-tensorboard $EXTRA \
      > "$OUT/hfplp_closing_s$seed.log" 2>&1 &
  else
    base=$(ls -d "$OUT/logs/hfplp/"*"_paper_s$seed" | head -1)
    # shellcheck disable=SC2046,SC2086
    $TRAIN --task hfplp --fine-tune "$base" --num-envs "$ENVS" --max-iterations "$ITERS" --max-minutes "$MINUTES" \
           --seed "$seed" --run-name "closing_s$seed" --logdir "$OUT/logs" --no-tensorboard \
           --set env.disturbance.enabled=false --set env.sim.capture_env_step=true --set train.save_interval=50 \
           $(paper_args hfplp) $SAMPLED $EXTRA \
           > "$OUT/hfplp_closing_s$seed.log" 2>&1 &
  fi
done
status=0
for job in $(jobs -p); do wait "$job" || status=$?; done
exit $status
