#!/usr/bin/env bash
# The own sim's walk test (hfplp-play --walk-test: flat, nominal, no forces, NUM_ENVS (16) envs x SECONDS_ s, default 20: the
# length of the 2026-12-24 tables; stage1_checks.sh's acceptance walk is 10 s) of committed
# checkpoints at several commanded speeds and env seeds, on the scene's ideal joints (damping and friction loss 0, the edge of
# stage 1's randomized range) and on the joints at the middle of the range each checkpoint trained on (its
# config.json's env.domain_rand: configs/hfplp.toml's damping U(0, 2.5) -> 1.25 N·m·s/rad, friction loss U(0, 0.3)
# -> 0.15 N·m). Issue 18's walk target is judged on the first; this tells whether a miss there is the policy's
# tracking or the joints it is tested on.
#
# Usage: tools/experiments/walk_vs_joints.sh OUT CHECKPOINT_FOLDER [...]
#   (env: CMDS, default "0.5 0.75 1.0 1.5"; JOINTS, default "ideal mid_range"; SEEDS, the env seeds of the walk, whose
#   start states differ, default "0"; SECONDS_, default 20; NUM_ENVS, default 16)
#   e.g. tools/experiments/walk_vs_joints.sh docs/training/2026-12-24_walk_vs_joints_cpu checkpoints/hfplp_rough
# Writes OUT/walk_vs_joints.csv (checkpoint, joints and their damping and friction loss, command, error, speed,
# falls, stance rms, tau_ff share, env seed, seconds).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:?usage: walk_vs_joints.sh OUT CHECKPOINT_FOLDER [...]}; shift
[ $# -gt 0 ] || { echo "walk_vs_joints.sh: name at least one checkpoint folder" >&2; exit 2; }
for c in "$@"; do [ -d "$c" ] || { echo "walk_vs_joints.sh: no checkpoint folder $c" >&2; exit 2; }; done
for j in ${JOINTS:-ideal mid_range}; do
  case $j in ideal|mid_range) ;; *) echo "walk_vs_joints.sh: JOINTS holds $j, not ideal or mid_range" >&2; exit 2 ;; esac
done
SECONDS_=${SECONDS_:-20}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} MKL_NUM_THREADS=${MKL_NUM_THREADS:-1}
mkdir -p "$OUT"; tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
csv=$OUT/walk_vs_joints.csv.tmp
echo "checkpoint,joints,joint_damping_Nms_per_rad,joint_friction_Nm,command_mps,vel_tracking_error_mps,speed_mps,falls,stance_rms_q_err_rad,stance_tau_ff_share,seed,seconds" > "$csv"
for ckpt in "$@"; do
  # the middle of the joint damping and friction loss ranges this checkpoint trained on
  mid=$(python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))["env"]["domain_rand"]
print(*(sum(d[k]) / 2 for k in ("joint_damping", "joint_friction")))' "$ckpt/config.json" 2> /dev/null) \
    || { echo "walk_vs_joints.sh: no env.domain_rand joint_damping and joint_friction ranges in $ckpt/config.json" >&2; exit 2; }
  read -r damping friction <<< "$mid"
  for joints in ${JOINTS:-ideal mid_range}; do
    if [ $joints = ideal ]; then d=0.0 f=0.0; else d=$damping f=$friction; fi
    sets=(--set "env.domain_rand.joint_damping=[$d,$d]" --set "env.domain_rand.joint_friction=[$f,$f]")
    for c in ${CMDS:-0.5 0.75 1.0 1.5}; do
      for seed in ${SEEDS:-0}; do
        rm -f "$tmp/walk.csv"  # the walk test merges into an existing table (a run's history): one table per walk
        hfplp-play "$ckpt" --walk-test "$tmp/walk.csv" --command "$c" 0 0 --seed "$seed" --seconds "$SECONDS_" --num-envs "${NUM_ENVS:-16}" \
          --device cpu "${sets[@]}" > "$tmp/log" 2>&1 || { cat "$tmp/log" >&2; exit 1; }
        python3 - "$tmp/walk.csv" "$ckpt" $joints "$d" "$f" "$c" "$seed" "$SECONDS_" >> "$csv" <<'PY'
import csv, sys
row = list(csv.DictReader(open(sys.argv[1])))[-1]
keys = ("vel_tracking_error_mps", "speed_mps", "falls", "stance_rms_q_err_rad", "stance_tau_ff_share")
print(",".join([*sys.argv[2:7], *(row[k] for k in keys), *sys.argv[7:9]]))
PY
        tail -1 "$csv"
      done
    done
  done
done
mv "$csv" "$OUT/walk_vs_joints.csv"
