#!/usr/bin/env bash
# What the joint randomization buys and costs (issue "Sim-to-sim and deployment", item 3): the walk
# test (flat, v_x = 1 m/s, the project's own sim, every other parameter nominal) of a run's newest
# checkpoint at several passive joint dampings, one at a time; the shipped Menagerie Go2 has 2 N·m·s/rad.
#
# Usage: tools/experiments/joint_damping_sweep.sh RUN_DIR OUT_CSV
#   (env: DAMPINGS="0.0 0.5 1.0 2.0 2.5" PLAY=hfplp-play SECONDS_=10)
# OUT_CSV: joint_damping_nms_per_rad, iteration, vel_tracking_error_mps, falls
set -euo pipefail
RUN=${1:?usage: joint_damping_sweep.sh RUN_DIR OUT_CSV}; OUT=${2:?usage: joint_damping_sweep.sh RUN_DIR OUT_CSV}
DAMPINGS=${DAMPINGS:-"0.0 0.5 1.0 2.0 2.5"}; PLAY=${PLAY:-hfplp-play}; S=${SECONDS_:-10}
[ -f "$RUN/config.json" ] || { echo "joint_damping_sweep.sh: RUN_DIR=$RUN has no config.json" >&2; exit 2; }
newest=$(ls -v "$RUN"/model_*.pt 2>/dev/null | tail -1)
[ -n "$newest" ] || { echo "joint_damping_sweep.sh: RUN_DIR=$RUN has no model_*.pt" >&2; exit 2; }
# the walk test runs every checkpoint of a run directory: give it one holding only the newest
one=$(mktemp -d); trap 'rm -rf "$one"' EXIT
ln -s "$(realpath "$RUN/config.json")" "$one/config.json"
ln -s "$(realpath "$newest")" "$one/$(basename "$newest")"
[ -f "$RUN/progress.csv" ] && ln -s "$(realpath "$RUN/progress.csv")" "$one/progress.csv"
tmp="$OUT.tmp"; echo "joint_damping_nms_per_rad,iteration,vel_tracking_error_mps,falls" > "$tmp"
for d in $DAMPINGS; do
  $PLAY "$one" --walk-test "$one/walk_$d.csv" --num-envs 16 --seconds "$S" \
        --set "env.domain_rand.joint_damping=[$d,$d]" > "$one/walk_$d.log" 2>&1 \
    || { cat "$one/walk_$d.log" >&2; exit 1; }
  python3 - "$one/walk_$d.csv" "$d" >> "$tmp" <<'EOF'
import csv, sys
row = list(csv.DictReader(open(sys.argv[1])))[-1]
print(f"{sys.argv[2]},{row['iteration']},{float(row['vel_tracking_error_mps']):.4f},{row['falls']}")
EOF
  tail -n 1 "$tmp"
done
mv "$tmp" "$OUT"
