#!/usr/bin/env bash
# Stage 2 as the paper defines it (issue "the paper's results"): each variant on its stage-1 base, on the
# rough-terrain curriculum with the paper's random forces (ramped in over the first 200 iterations), the
# paper's rewards (tools/experiments/paper_protocol.sh), the same env count and iteration budget for every
# variant. Runs are named seed<N> under OUT_DIR/<task>/ and resume themselves when their folder exists, so
# calls of a few minutes add up. An HFPLP base trained with the PD split in the actuator (checkpoints/hfplp_rough_split)
# gives its variants the same split. The twin of stage1_paper.sh; tools/reproduce.sh and the device call's s2train
# stage run it.
#
# Usage: tools/experiments/stage2_paper.sh OUT_DIR HFPLP_BASE DREAMWAQ_BASE [VARIANT ...]
#   VARIANT: hfplp_ft dreamwaq_ft hfplp_daac hfplp_daac_wo_do dreamwaq_daac (default: all five)
#   (env: SEEDS="1 2 3" ENVS=4096 MAXIT=1000 MINUTES=100000 PARALLEL=1 TRAIN=hfplp-train EXTRA="...")
#   PARALLEL=1 runs every variant x seed side by side on the one device; 0 one after the other.
set -euo pipefail
OUT=${1:?usage: stage2_paper.sh OUT_DIR HFPLP_BASE DREAMWAQ_BASE [VARIANT ...]}
H=${2:?usage: stage2_paper.sh OUT_DIR HFPLP_BASE DREAMWAQ_BASE [VARIANT ...]}
D=${3:?usage: stage2_paper.sh OUT_DIR HFPLP_BASE DREAMWAQ_BASE [VARIANT ...]}
shift 3
VARIANTS=${*:-"hfplp_ft dreamwaq_ft hfplp_daac hfplp_daac_wo_do dreamwaq_daac"}
SEEDS=${SEEDS:-"1 2 3"}; ENVS=${ENVS:-4096}; MAXIT=${MAXIT:-1000}; MINUTES=${MINUTES:-100000}
PARALLEL=${PARALLEL:-1}; TRAIN=${TRAIN:-hfplp-train}; EXTRA=${EXTRA:-}
. "$(dirname "$0")/paper_protocol.sh"
mkdir -p "$OUT"

base_of() {  # the stage-1 base of variant $1: its family's
  case "$1" in hfplp_*) echo "$H" ;; *) echo "$D" ;; esac
}
base_args() {  # how variant $1 starts from its stage-1 base
  case "$1" in
    hfplp_ft | dreamwaq_ft) echo "--fine-tune $(base_of "$1")" ;;
    hfplp_daac | hfplp_daac_wo_do | dreamwaq_daac) echo "--base $(base_of "$1")" ;;
    *) echo "stage2_paper.sh: unknown variant $1 (hfplp_ft dreamwaq_ft hfplp_daac hfplp_daac_wo_do dreamwaq_daac)" >&2
       return 2 ;;
  esac
}

run_one() {  # TASK SEED: a new run, or the existing one resumed
  # shellcheck disable=SC2046
  train_run "$OUT/${1}_seed$2.log" "$OUT/$1" "seed$2" \
    --task "$1" $(base_args "$1") --num-envs "$ENVS" --seed "$2" --run-name "seed$2" --logdir "$OUT" \
    --set env.disturbance.enabled=true --set env.disturbance.curriculum_steps=4800 $(paper_args "$1") $(base_split_args "$1" "$H")
}

# every name checked before anything starts, and the stage-1 base of every run that starts fresh (a run that resumes
# reads its own folder, so a call that only resumes needs no base)
for task in $VARIANTS; do base_args "$task" > /dev/null; done
for seed in $SEEDS; do
  for task in $VARIANTS; do
    [ -z "$(find_run "$OUT/$task" "seed$seed")" ] || continue
    base=$(base_of "$task")
    [ -e "$base" ] || { echo "stage2_paper.sh: no stage-1 base $base for $task seed $seed" >&2; exit 2; }
  done
done
status=0
for seed in $SEEDS; do
  for task in $VARIANTS; do
    if [ "$PARALLEL" = 1 ]; then run_one "$task" "$seed" & else run_one "$task" "$seed" || status=$?; fi
  done
done
for job in $(jobs -p); do wait "$job" || status=$?; done
exit $status
