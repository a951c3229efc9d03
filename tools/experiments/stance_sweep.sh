#!/usr/bin/env bash
# HFPLP with the paper's joint-tracking term (-0.2): which action parameterization lets the
# feed-forward torque carry the stance? Four candidates x two seeds, side by side on one GPU, flat
# ground, the same env-step budget (ITER iterations x ENVS envs x 24 steps), then the walk test and
# the joint report of each run's last checkpoint (docs/training.md, "stance sweep").
#
#   control  torque_scale 1 N·m, q_ref of the sampled action (today's hfplp, term switched on)
#   scale5   torque_scale 5 N·m                         (one change against control)
#   stance   feed-forward offset = the stance torques    (one change against control)
#   mean     stance + the term on the policy's mean action (one change against stance)
#
# Usage: tools/experiments/stance_sweep.sh OUT_DIR
#   (env: ITER=200 ENVS=2048 SEEDS="1 2" MINUTES=7 CANDIDATES="control scale5 stance mean" TRAIN="hfplp-train",
#    EXTRA="more hfplp-train arguments", e.g. "--device cpu --set env.sim.capture_env_step=false" for a CPU smoke run)
set -euo pipefail
OUT=${1:?usage: stance_sweep.sh OUT_DIR}
ITER=${ITER:-200}; ENVS=${ENVS:-2048}; SEEDS=${SEEDS:-"1 2"}; MINUTES=${MINUTES:-7}
EXTRA=${EXTRA:-}; TRAIN=${TRAIN:-hfplp-train}; PLAY=${PLAY:-hfplp-play}; CANDIDATES=${CANDIDATES:-"control scale5 stance mean"}
mkdir -p "$OUT"
declare -A CAND=(
  [control]=""
  [scale5]="--set env.actuator.torque_scale=5.0"
  [stance]="--set env.actuator.feedforward_offset=\"stance\""
  [mean]="--set env.actuator.feedforward_offset=\"stance\" --set env.rewards.joint_tracking_target=\"mean\""
)
common="--task hfplp --num-envs $ENVS --max-iterations $ITER --max-minutes $MINUTES --logdir $OUT/logs --no-tensorboard
        --set env.terrain.kind=plane --set env.rewards.weights.joint_tracking=-0.2
        --set env.sim.capture_env_step=true --set train.save_interval=100"
for name in $CANDIDATES; do
  for seed in $SEEDS; do
    # shellcheck disable=SC2086
    $TRAIN $common ${CAND[$name]} $EXTRA --seed "$seed" --run-name "${name}_s${seed}" > "$OUT/${name}_s${seed}.log" 2>&1 &
  done
done
wait
for run in "$OUT"/logs/hfplp/*; do
  name=$(basename "$run" | sed 's/^[0-9_-]*//')
  $PLAY "$run" --walk-test "$OUT/walk_${name}.csv" --num-envs 16 --seconds 10 > "$OUT/walk_${name}.log" 2>&1 &
  $PLAY "$run" --joint-report "$OUT/joints_${name}.csv" --num-envs 16 --seconds 10 > "$OUT/joints_${name}.log" 2>&1 &
done
wait
