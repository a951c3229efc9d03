#!/usr/bin/env bash
# The paper's rewards switched on once walking has emerged (issue "HFPLP as the paper defines it",
# item 1: a weight curriculum 0 -> -0.2): fine-tune a walking stage-1 checkpoint with DreamWaQ's full
# reward set and the joint-tracking term at -0.2 on the policy's mean action, no random forces, then
# run the acceptance checks (stage1_checks.sh) on each seed's newest checkpoint. The checkpoint keeps
# its own tau_ff zero (hfplp-train refuses a fine-tune that changes env.actuator.feedforward_offset).
# Changing the reward set is the only difference from a fine-tune of the task as configured.
#
# Usage: tools/experiments/paper_terms_finetune.sh OUT_DIR
#   (env: CKPT=checkpoints/hfplp_rough_dist/model_2999.pt SEEDS="1 2" ENVS=128 ITER=1001 DEVICE=cpu
#         CONTROL=1 also runs the same fine-tune with the task's rewards, EXTRA="...")
set -euo pipefail
OUT=${1:?usage: paper_terms_finetune.sh OUT_DIR}
CKPT=${CKPT:-checkpoints/hfplp_rough_dist/model_2999.pt}
SEEDS=${SEEDS:-"1 2"}; ENVS=${ENVS:-128}; ITER=${ITER:-1001}; DEVICE=${DEVICE:-cpu}; EXTRA=${EXTRA:-}
[ -f "$CKPT" ] || { echo "paper_terms_finetune.sh: CKPT=$CKPT is not a file" >&2; exit 2; }
. "$(dirname "$0")/paper_protocol.sh"
mkdir -p "$OUT"
candidates="paper_terms"; [ "${CONTROL:-0}" = 1 ] && candidates="paper_terms control"
for cand in $candidates; do
  args=""; [ "$cand" = paper_terms ] && args="$PAPER_REWARDS $HFPLP_TRACKING"
  for seed in $SEEDS; do
    # one thread each: on a CPU the seeds run side by side on separate cores
    # shellcheck disable=SC2086
    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 hfplp-train --task hfplp --device "$DEVICE" --num-envs "$ENVS" \
      --max-iterations "$ITER" --seed "$seed" --fine-tune "$CKPT" --run-name "${cand}_finetune_s$seed" \
      --logdir "$OUT/logs" --no-tensorboard --set train.save_interval=100 \
      --set env.disturbance.enabled=false $args $EXTRA > "$OUT/${cand}_s$seed.log" 2>&1 &
  done
done
wait
for run in "$OUT"/logs/hfplp/*_finetune_s*; do
  "$(dirname "$0")/stage1_checks.sh" "$run" "$OUT/checks/$(basename "$run")"
done
