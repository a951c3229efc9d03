#!/usr/bin/env bash
# The velocity-estimator A/B of DreamWaQ's stage 1 (docs/sim2sim.md, "Does the observation carry the speed?"):
# each seed's stage-1 DreamWaQ fine-tuned ITERS iterations under the same protocol, once as it was trained
# (arm "shared": CENet's velocity code also feeds the reconstruction, DreamWaQ's form) and once with the decoder
# reading the velocity estimate detached (arm "detached": train.actor.detach_velocity=true), and once with the
# policy reading the true base velocity instead of CENet's (arm "oracle": train.actor.velocity_input=oracle, the
# upper bound of any estimator; not exportable), and once with the policy learning on the true velocity and deployed
# on the detached CENet's estimate (arm "teacher": train.actor.velocity_input=teacher, detach_velocity=true), and
# once with the policy reading the stance legs' odometry (arm "odometry": train.actor.velocity_input=odometry, a
# deployable kinematic estimate from the joints, gyro and foot contacts), and once on the odometry with the forward
# command range widened to ±1.5 m/s (arm "odometry_wide": 1 m/s inside the range), and once on the odometry with
# the feet counted as standing from 20 N of vertical force rather than 1 N (arm "odometry_20n":
# env.observations.odometry_contact_force=20; on the shipped MJCF's soft contacts a 1 N flag counts swinging feet),
# all side by side.
# Runs <date>_est_<arm>_s<seed> in OUT_DIR/logs/dreamwaq/; each resumes itself when its folder exists.
#
# Usage: tools/experiments/estimator_finetune.sh OUT_DIR BASE_S1 [BASE_S2 ...]   (the stage-1 run of seed 1, 2, ...,
#        or of FIRST_SEED, FIRST_SEED + 1, ...;
#        env: ARMS="shared detached" ENVS=4096 ITERS=300 MINUTES=8 TRAIN=hfplp-train EXTRA="..." WARMUP=20)
set -euo pipefail
OUT=${1:?usage: estimator_finetune.sh OUT_DIR BASE_S1 [BASE_S2 ...]}; shift
[ $# -ge 1 ] || { echo "estimator_finetune.sh: name at least one stage-1 DreamWaQ run" >&2; exit 2; }
ARMS=${ARMS:-"shared detached"}; ENVS=${ENVS:-4096}; ITERS=${ITERS:-300}; MINUTES=${MINUTES:-8}
TRAIN=${TRAIN:-hfplp-train}; EXTRA=${EXTRA:-}
. "$(dirname "$0")/paper_protocol.sh"
MAXIT=$ITERS; mkdir -p "$OUT"
for base in "$@"; do [ -e "$base" ] || { echo "estimator_finetune.sh: no stage-1 run $base" >&2; exit 2; }; done
arm_settings() {  # ARM: its train.actor.detach_velocity, train.actor.velocity_input and further settings
  case "$1" in
    shared) echo "false estimate" ;; detached) echo "true estimate" ;;
    oracle) echo "false oracle" ;; teacher) echo "true teacher" ;; odometry) echo "false odometry" ;;
    odometry_wide) echo "false odometry --set env.commands.lin_vel_x=[-1.5,1.5]" ;;
    odometry_20n) echo "false odometry --set env.observations.odometry_contact_force=20" ;;
    *) echo "estimator_finetune.sh: unknown arm '$1' (shared, detached, oracle, teacher, odometry, odometry_wide or" \
            "odometry_20n)" >&2
       return 2 ;;
  esac
}
for arm in $ARMS; do arm_settings "$arm" > /dev/null || exit 2; done  # every arm checked before anything starts
seed=$(( ${FIRST_SEED:-1} - 1 ))
for base in "$@"; do
  seed=$((seed + 1))
  for arm in $ARMS; do
    read -r detach velocity settings <<< "$(arm_settings "$arm")"
    # shellcheck disable=SC2046,SC2086
    train_run "$OUT/dreamwaq_est_${arm}_s$seed.log" "$OUT/logs/dreamwaq" "est_${arm}_s$seed" \
      --task dreamwaq --fine-tune "$base" --num-envs "$ENVS" --seed "$seed" --run-name "est_${arm}_s$seed" \
      --logdir "$OUT/logs" --set env.disturbance.enabled=false --set env.sim.capture_env_step=true \
      --set train.save_interval=50 --set train.actor.detach_velocity=$detach \
      --set train.actor.velocity_input=$velocity --set train.critic_warmup_iterations=$WARMUP $(paper_args dreamwaq) \
      $settings &
  done
done
status=0
for job in $(jobs -p); do wait "$job" || status=$?; done
exit $status
