#!/usr/bin/env bash
# The training's random forces in the project's own sim (hfplp-play: plane, v_x = 0.5 m/s, 32 envs x 10 s, env
# seed 7, the force distribution and the rest of the randomization as trained), once with ideal joints and once
# with the shipped Menagerie MJCF's (joint damping 2 N·m·s/rad, friction loss 0.2 N·m on every joint): does a
# policy that falls under pushes on the shipped MJCF (push_margin.py) fall in the training simulator with the
# same joints too? One row per policy and joints: falls (of 32) and the tracking error.
#
# Usage: tools/experiments/own_sim_forces_joints.sh OUT_CSV NAME=CHECKPOINT [NAME=CHECKPOINT ...]
set -euo pipefail
OUT=${1:?usage: own_sim_forces_joints.sh OUT_CSV NAME=CHECKPOINT ...}; shift
[ $# -gt 0 ] || { echo "own_sim_forces_joints.sh: give at least one NAME=CHECKPOINT" >&2; exit 2; }
for spec in "$@"; do
  [[ $spec == *=* && -e ${spec#*=} ]] || { echo "own_sim_forces_joints.sh: expected NAME=CHECKPOINT with an existing file, got '$spec'" >&2; exit 2; }
done
tmp=$(mktemp); echo "policy,joints,falls,error_mps" > "$tmp"
for spec in "$@"; do
  name=${spec%%=*}; ckpt=${spec#*=}
  for joints in "ideal 0.0 0.0" "shipped 2.0 0.2"; do
    read -r label damping friction <<< "$joints"
    line=$(hfplp-play "$ckpt" --num-envs 32 --seconds 10 --command 0.5 0 0 --seed 7 \
      --set env.disturbance.enabled=true --set env.terrain.kind=\"plane\" \
      --set "env.domain_rand.joint_damping=[$damping,$damping]" --set "env.domain_rand.joint_friction=[$friction,$friction]" 2>&1 \
      | grep "velocity tracking error")
    err=$(sed -E 's/.*error ([0-9.]+) m\/s.*/\1/' <<< "$line"); falls=$(sed -E 's/.*, ([0-9]+) falls.*/\1/' <<< "$line")
    echo "$name,$label,$falls,$err" | tee -a "$tmp"
  done
done
mv "$tmp" "$OUT"
