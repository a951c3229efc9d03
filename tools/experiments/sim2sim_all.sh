#!/usr/bin/env bash
# Every committed checkpoint (stage 1, -FT, and the DAAC variants on their frozen bases) through
# hfplp-sim2sim on the shipped Menagerie Go2: stand, walk at 1 m/s, a 40 N push at 0.5 m/s, 5 kg.
# Writes docs/sim2sim/<checkpoint>.csv. Usage: tools/experiments/sim2sim_all.sh [OUT_DIR]
set -euo pipefail
OUT=${1:-docs/sim2sim}
mkdir -p "$OUT"
for c in hfplp_rough dreamwaq_rough hfplp_rough_dist dreamwaq_rough_dist hfplp_flat dreamwaq_flat hfplp_ft dreamwaq_ft hfplp_daac hfplp_daac_wo_do dreamwaq_daac; do
  exported=$(mktemp -d)
  hfplp-export "checkpoints/$c" --out "$exported" --format jit > /dev/null
  echo "== $c"
  hfplp-sim2sim "$exported" --scenario all --seconds 10 --csv "$OUT/$c.csv" | grep -v wrote
  rm -rf "$exported"
done
