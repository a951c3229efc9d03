#!/usr/bin/env bash
# Every committed checkpoint (stage 1, -FT, and the DAAC variants on their frozen bases), or the ones named,
# through hfplp-sim2sim on the shipped Menagerie Go2: stand, walk at 1 m/s, a 40 N push at 0.5 m/s, 5 kg.
# Writes OUT_DIR/<checkpoint>.csv.
# Usage: tools/experiments/sim2sim_all.sh [OUT_DIR [CHECKPOINT ...]]   (OUT_DIR default docs/sim2sim; CHECKPOINT: a
#        folder name under checkpoints/, default every one)
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:-docs/sim2sim}; shift || true
if [ $# -eq 0 ]; then
  set -- $(for d in checkpoints/*/; do basename "$d"; done)
fi
for c in "$@"; do [ -d "checkpoints/$c" ] || { echo "sim2sim_all.sh: no checkpoint folder checkpoints/$c" >&2; exit 2; }; done
mkdir -p "$OUT"
for c in "$@"; do
  exported=$(mktemp -d)
  hfplp-export "checkpoints/$c" --out "$exported" --format jit > /dev/null
  echo "== $c"
  hfplp-sim2sim "$exported" --scenario all --seconds 10 --csv "$OUT/$c.csv" | grep -v wrote
  rm -rf "$exported"
done
