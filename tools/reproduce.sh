#!/usr/bin/env bash
# Reproduce the paper's pipeline end to end on one GPU: stage 1 (HFPLP, DreamWaQ), stage 2 (the five
# variants over seeds), learning curves (Fig. 4), and every evaluation scenario with its report.
#
#   tools/reproduce.sh                    # full lengths (hours on one GPU)
#   MINUTES1=20 MINUTES2=15 SEEDS="1 2 3" tools/reproduce.sh
#
# Knobs (environment): LOGDIR (runs), OUT (docs/results), DEVICE (cuda), ENVS1 (4096), ENVS2 (4096),
# MINUTES1 / MINUTES2 (wall-time cap per run of stage 1 / 2; empty = the task's max_iterations),
# SEEDS (1 2 3), PARALLEL (0: stage-2 runs one after another; 1: side by side on the one GPU),
# EXTRA1 (extra hfplp-train arguments for stage 1, e.g. "--set env.terrain.kind=plane").
set -euo pipefail
LOGDIR=${LOGDIR:-runs}; OUT=${OUT:-docs/results}; DEVICE=${DEVICE:-cuda}
ENVS1=${ENVS1:-4096}; ENVS2=${ENVS2:-4096}; SEEDS=${SEEDS:-1 2 3}; PARALLEL=${PARALLEL:-0}
cap(){ [ -n "${1:-}" ] && echo "--max-minutes $1" || true; }
train(){ python -m hfplp_newton.tools.train --device "$DEVICE" --logdir "$LOGDIR" "$@"; }
newest(){ ls -d "$LOGDIR/$1"/*"$2" | tail -1; }

hfplp-warmup --task hfplp --device "$DEVICE"
# stage 1
for task in hfplp dreamwaq; do
  train --task $task --num-envs "$ENVS1" --run-name stage1 $(cap "${MINUTES1:-}") ${EXTRA1:-}
done
H=$(newest hfplp stage1); D=$(newest dreamwaq stage1)
# stage 2: HFPLP-FT, DreamWaQ-FT, HFPLP-DAAC, HFPLP-DAAC w/o DO, DreamWaQ-DAAC, per seed
for seed in $SEEDS; do
  for spec in "hfplp_ft --fine-tune $H" "dreamwaq_ft --fine-tune $D" "hfplp_daac --base $H" \
              "hfplp_daac_wo_do --base $H" "dreamwaq_daac --base $D"; do
    if [ "$PARALLEL" = 0 ]; then
      train --task $spec --num-envs "$ENVS2" --seed "$seed" --run-name "seed$seed" $(cap "${MINUTES2:-}")
    else
      train --task $spec --num-envs "$ENVS2" --seed "$seed" --run-name "seed$seed" $(cap "${MINUTES2:-}") &
    fi
  done
done
wait
group(){ echo "$1=$(ls -d "$LOGDIR/$2"/*seed* | paste -sd, -)"; }
hfplp-curves --group "$(group DreamWaQ-FT dreamwaq_ft)" --group "$(group DreamWaQ-DAAC dreamwaq_daac)" \
  --group "$(group HFPLP-FT hfplp_ft)" --group "$(group 'HFPLP-DAAC w/o DO' hfplp_daac_wo_do)" \
  --group "$(group HFPLP-DAAC hfplp_daac)" --out "$OUT/learning_curves"
first(){ ls -d "$LOGDIR/$1"/*seed"${SEEDS%% *}" | tail -1; }
hfplp-eval --device "$DEVICE" --out "$OUT" --scenario all --policy "DreamWaQ=$D" --policy "HFPLP=$H" \
  --policy "DreamWaQ-FT=$(first dreamwaq_ft)" --policy "DreamWaQ-DAAC=$(first dreamwaq_daac)" \
  --policy "HFPLP-FT=$(first hfplp_ft)" --policy "HFPLP-DAAC w/o DO=$(first hfplp_daac_wo_do)" \
  --policy "HFPLP-DAAC=$(first hfplp_daac)"
