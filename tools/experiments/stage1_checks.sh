#!/usr/bin/env bash
# The acceptance checks of a stage-1 run (issue "HFPLP as the paper defines it", item 3, and the
# sim2sim transfer target), on the CPU: the walk test of every kept checkpoint (flat, v_x = 1 m/s, with
# its stance rms(q_ref - q) and tau_ff share: acceptance.json names the first checkpoint meeting them),
# the joint report of the newest (per leg, stance/swing rms(q_ref - q), tau_ff share), and hfplp-sim2sim on
# the shipped Menagerie Go2 (stand, walk at 1 m/s, the 40 N push at 0.5 m/s from both sides at four starts over a
# trot's two stances, 5 kg) of its export; then the
# verdict against the issues' targets (tools/experiments/acceptance.py -> OUT_DIR/acceptance.json).
#
# The walk test and the joint report run WALK_ENVS (64) envs from random start states: at 16 envs (the checks until
# 2026-12-25) the walk error moved by 0.002 m/s (std) with the env seed alone, enough to flip a target met at the edge
# (docs/training.md, 2026-12-25, CPU).
#
# Usage: tools/experiments/stage1_checks.sh RUN_DIR OUT_DIR   (env: PLAY=hfplp-play SECONDS_=10 WALK_ENVS=64)
set -euo pipefail
RUN=${1:?usage: stage1_checks.sh RUN_DIR OUT_DIR}; OUT=${2:?usage: stage1_checks.sh RUN_DIR OUT_DIR}
PLAY=${PLAY:-hfplp-play}; S=${SECONDS_:-10}; N=${WALK_ENVS:-64}
mkdir -p "$OUT"
$PLAY "$RUN" --walk-test "$OUT/walk_test.csv" --num-envs "$N" --seconds "$S" > "$OUT/walk_test.log" 2>&1 &
$PLAY "$RUN" --joint-report "$OUT/joint_report.csv" --num-envs "$N" --seconds "$S" > "$OUT/joint_report.log" 2>&1 &
exported=$(mktemp -d)
hfplp-export "$RUN" --out "$exported" --format jit > /dev/null
hfplp-sim2sim "$exported" --scenario all --push-trials 4 --seconds "$S" --csv "$OUT/sim2sim.csv" > "$OUT/sim2sim.log" 2>&1
rm -rf "$exported"
wait
tail -n 3 "$OUT/walk_test.log" "$OUT/joint_report.log"; grep -v wrote "$OUT/sim2sim.log"
progress=(); if [ -f "$RUN/progress.csv" ]; then progress=("$RUN/progress.csv"); fi  # judged from its plateau on, too
python3 "$(dirname "$0")/acceptance.py" "$OUT" "${progress[@]}" || [ $? -eq 1 ]   # 1: a target missed, 2: a CSV missing
