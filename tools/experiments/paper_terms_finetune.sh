#!/usr/bin/env bash
# The paper's rewards switched on once walking has emerged (issue "HFPLP as the paper defines it",
# item 1: a weight curriculum 0 -> -0.2): fine-tune a walking stage-1 checkpoint with DreamWaQ's full
# reward set and the joint-tracking term at -0.2 on the policy's mean action, no random forces, then
# run the acceptance checks (stage1_checks.sh) on each seed's newest checkpoint. The checkpoint keeps
# its own tau_ff zero (hfplp-train refuses a fine-tune that changes env.actuator.feedforward_offset).
# Changing the reward set is the only difference from a fine-tune of the task as configured.
#
# Usage: tools/experiments/paper_terms_finetune.sh OUT_DIR
#   (env: CKPT=checkpoints/hfplp_rough_dist/model_2999.pt (a "{seed}" in it becomes each seed's number, so that
#         each seed fine-tunes its own earlier run: a second phase) SEEDS="1 2" ENVS=128 ITER=1001 DEVICE=cpu EXTRA="..."
#         RESUME_TO=N: then resume every run to N iterations before the checks, as a fine-tune cut by a call
#         limit continues (a resumed segment draws its own noise, so ITER=501 RESUME_TO=1001 is one protocol
#         and ITER=1001 another)
#         CANDIDATES="paper_terms control noclip mean_actions": the paper's rewards; the task's own rewards
#         (the control); the paper's rewards without the clip at zero (env.rewards.only_positive=false); the
#         paper's rewards with action_rate and smoothness on the mean action (env.rewards.action_terms_target);
#         nodr: the control without the joint randomization (env.domain_rand joint_damping, joint_friction,
#         armature_factor at the scene's values), which separates what the randomization costs on ideal
#         joints from what the small batch costs; paper_terms_x5: paper_terms at tau_ff = 5 N·m x a, the
#         checkpoint rescaled to act the same (hfplp_newton.rl.reparam), so that PPO's steps, its noise
#         and the action terms reach 5x as far in N·m; paper_terms_x5_mean: paper_terms_x5 with action_rate and
#         smoothness on the mean action; paper_terms_x5_mean_jt1: paper_terms_x5_mean with joint tracking at -1.0,
#         five times the paper's weight: does the weight or the fine-tune's length cap the tau_ff share?;
#         paper_terms_x5_centered: paper_terms_x5_mean with joint tracking charged "centered" instead of on the
#         mean action, so that each sample's q_ref is judged against q (env.rewards.joint_tracking_target);
#         paper_terms_x5_sampled: the same with joint tracking on the sampled action, noise charged too)
set -euo pipefail
OUT=${1:?usage: paper_terms_finetune.sh OUT_DIR}
CKPT=${CKPT:-checkpoints/hfplp_rough_dist/model_2999.pt}
SEEDS=${SEEDS:-"1 2"}; ENVS=${ENVS:-128}; ITER=${ITER:-1001}; DEVICE=${DEVICE:-cpu}; EXTRA=${EXTRA:-}
for seed in $SEEDS; do
  [ -f "${CKPT//\{seed\}/$seed}" ] || { echo "paper_terms_finetune.sh: CKPT=${CKPT//\{seed\}/$seed} is not a file" >&2; exit 2; }
done
if [ -n "${RESUME_TO:-}" ] && ! { [[ $RESUME_TO =~ ^[0-9]+$ ]] && [ "$RESUME_TO" -gt "$ITER" ]; }; then
  echo "paper_terms_finetune.sh: RESUME_TO=$RESUME_TO must be an iteration count above ITER=$ITER" >&2; exit 2
fi
. "$(dirname "$0")/paper_protocol.sh"
mkdir -p "$OUT"
args_of() {
  case $1 in
    paper_terms) echo "$PAPER_REWARDS $HFPLP_TRACKING" ;;
    control) echo "" ;;
    noclip) echo "$PAPER_REWARDS $HFPLP_TRACKING --set env.rewards.only_positive=false" ;;
    mean_actions) echo "$PAPER_REWARDS $HFPLP_TRACKING --set env.rewards.action_terms_target=\"mean\"" ;;
    paper_terms_x5) echo "$PAPER_REWARDS $HFPLP_TRACKING --set env.actuator.torque_scale=5.0" ;;
    paper_terms_x5_mean) echo "$PAPER_REWARDS $HFPLP_TRACKING --set env.actuator.torque_scale=5.0
                               --set env.rewards.action_terms_target=\"mean\"" ;;
    paper_terms_x5_mean_jt1) echo "$(args_of paper_terms_x5_mean) --set env.rewards.weights.joint_tracking=-1.0" ;;
    paper_terms_x5_centered) echo "$(args_of paper_terms_x5_mean) --set env.rewards.joint_tracking_target=\"centered\"" ;;
    paper_terms_x5_sampled) echo "$(args_of paper_terms_x5_mean) --set env.rewards.joint_tracking_target=\"sampled\"" ;;
    nodr) echo "--set env.domain_rand.joint_damping=[0.0,0.0] --set env.domain_rand.joint_friction=[0.0,0.0]
                --set env.domain_rand.armature_factor=[1.0,1.0]" ;;
    *) echo "paper_terms_finetune.sh: unknown candidate $1 in CANDIDATES (paper_terms, control, noclip," \
            "mean_actions, nodr, paper_terms_x5," \
            "paper_terms_x5_mean, paper_terms_x5_mean_jt1, paper_terms_x5_centered," \
            "paper_terms_x5_sampled)" >&2; return 2 ;;
  esac
}
CANDIDATES=${CANDIDATES:-paper_terms}
for cand in $CANDIDATES; do args_of "$cand" > /dev/null; done   # every name checked before a run starts
for cand in $CANDIDATES; do
  args=$(args_of "$cand")
  for seed in $SEEDS; do
    # one thread each: on a CPU the seeds run side by side on separate cores
    # shellcheck disable=SC2086
    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 hfplp-train --task hfplp --device "$DEVICE" --num-envs "$ENVS" \
      --max-iterations "$ITER" --seed "$seed" --fine-tune "${CKPT//\{seed\}/$seed}" --run-name "${cand}_finetune_s$seed" \
      --logdir "$OUT/logs" --no-tensorboard --set train.save_interval=100 \
      --set env.disturbance.enabled=false $args $EXTRA > "$OUT/${cand}_s$seed.log" 2>&1 &
  done
done
wait
if [ -n "${RESUME_TO:-}" ]; then
  for run in "$OUT"/logs/hfplp/*_finetune_s*; do
    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 hfplp-train --resume "$run" --device "$DEVICE" --max-iterations "$RESUME_TO" \
      --no-tensorboard > "$run.resume.log" 2>&1 &
  done
  wait
fi
for run in "$OUT"/logs/hfplp/*_finetune_s*; do
  "$(dirname "$0")/stage1_checks.sh" "$run" "$OUT/checks/$(basename "$run")"
done
