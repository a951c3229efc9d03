#!/usr/bin/env bash
# The evaluation over seeds of docs/results.md in one command: every scenario of hfplp-eval for the two stage-1
# bases and the five stage-2 variants, each variant with one committed checkpoint per seed
# (checkpoints/<variant>_rough<suffix>, suffix "" for seed 1, "_s2" for seed 2, ...), on the CPU in two processes
# side by side (the scenarios split as in docs/results.md), then the report (OUT/report.md, mean ± std over seeds).
#
# Usage: tools/experiments/eval_stage2_seeds.sh OUT [SUFFIX ...]      (default suffixes: "" _s2; "" _s2 _s3 for three)
#   e.g. tools/experiments/eval_stage2_seeds.sh docs/results_rough_s2_seeds123_98M "" _s2 _s3
# Knobs (environment): EVAL (hfplp-eval), DEVICE (cpu); a series of its own: HFPLP_TAG / DREAMWAQ_TAG (default _rough:
# checkpoints/<variant><tag><suffix>) and HFPLP_BASE / DREAMWAQ_BASE (the stage-1 rows, default
# checkpoints/{hfplp,dreamwaq}_rough), e.g. the 197 M series of docs/results.md (2026-12-25 13:00):
#   HFPLP_TAG=_rough_split DREAMWAQ_TAG=_rough_197m HFPLP_BASE=checkpoints/hfplp_rough_split \
#     tools/experiments/eval_stage2_seeds.sh docs/results_197m "" _s2 _s3
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:?usage: eval_stage2_seeds.sh OUT [SUFFIX ...]}; shift
[ $# -gt 0 ] || set -- "" _s2
EVAL=${EVAL:-hfplp-eval}; DEVICE=${DEVICE:-cpu}
. tools/experiments/paper_protocol.sh
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} MKL_NUM_THREADS=${MKL_NUM_THREADS:-1}
HFPLP_TAG=${HFPLP_TAG:-_rough}; DREAMWAQ_TAG=${DREAMWAQ_TAG:-_rough}
HFPLP_BASE=${HFPLP_BASE:-checkpoints/hfplp_rough}; DREAMWAQ_BASE=${DREAMWAQ_BASE:-checkpoints/dreamwaq_rough}
for base in "$HFPLP_BASE" "$DREAMWAQ_BASE"; do
  [ -d "$base" ] || { echo "eval_stage2_seeds.sh: no stage-1 checkpoint folder $base" >&2; exit 2; }
done
policies=(--policy "DreamWaQ=$DREAMWAQ_BASE" --policy "HFPLP=$HFPLP_BASE")
for v in "${STAGE2_VARIANTS[@]}"; do
  seeds=()
  case ${v#*=} in hfplp_*) tag=$HFPLP_TAG ;; *) tag=$DREAMWAQ_TAG ;; esac
  for s in "$@"; do
    d=checkpoints/${v#*=}$tag$s
    [ -d "$d" ] || { echo "eval_stage2_seeds.sh: no checkpoint folder $d (suffix '$s')" >&2; exit 2; }
    seeds+=("$d")
  done
  policies+=(--policy "${v%%=*}=$(IFS=,; echo "${seeds[*]}")")
done
mkdir -p "$OUT"
"$EVAL" "${policies[@]}" --scenario joint_tracking disturbance ablation kp random_forces --out "$OUT" --device "$DEVICE" &
first=$!
"$EVAL" "${policies[@]}" --scenario payload impact tsne terrain return --out "$OUT" --device "$DEVICE"
wait $first
"$EVAL" "${policies[@]}" --report-only --out "$OUT"
