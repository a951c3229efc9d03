#!/usr/bin/env bash
# Reproduce the paper's pipeline end to end on one GPU, with the protocol of the paper's variants:
#   stage 1  HFPLP and DreamWaQ on the rough-terrain curriculum without random forces, with the paper's
#            rewards (tools/experiments/stage1_paper.sh, seed 1), then HFPLP's closing phase on the paper's sampled
#            charge with the PD split in the actuator (tools/experiments/stage1_closing.sh, pd_fraction 0.25,
#            CLOSE_IT iterations: checkpoints/hfplp_rough_split's protocol), the HFPLP variants' base; with the
#            speed loop written in and faded in (speed_feedback.py --gain 1 --fade-in 1), the HFPLP evaluated
#   stage 2  the five variants x SEEDS on the rough-terrain curriculum with the paper's random forces
#            (ramped in over 200 iterations), the same env-step budget for every variant (ITER2 x ENVS2 x 24)
#   then     learning curves (Fig. 4) with each group's plateau, and every evaluation scenario over the
#            seeds (mean ± std, per-seed rows in <scenario>_seeds.csv) into OUT/report.md
# Every run resumes when its folder exists, so the script can be called again after a stop.
#
#   tools/reproduce.sh                                      # full lengths (hours on one GPU)
#   SEEDS="1 2 3 4 5" PARALLEL=1 tools/reproduce.sh         # stage-2 runs side by side on the one GPU
#
# Knobs (environment): LOGDIR (runs/paper), OUT (docs/results), DEVICE (cuda), ENVS1 / ENVS2 (4096),
# ITER1 (3000) / CLOSE_IT (400) / ITER2 (1000) iterations, MINUTES1 / MINUTES2 (wall-time cap per run, default none),
# SEEDS (1 2 3), PARALLEL (0), TRIALS (10), TIME_SCALE (1.0), EXTRA1 / EXTRA2 (more hfplp-train arguments).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LOGDIR=${LOGDIR:-runs/paper}; OUT=${OUT:-docs/results}; DEVICE=${DEVICE:-cuda}
ENVS1=${ENVS1:-4096}; ENVS2=${ENVS2:-4096}; ITER1=${ITER1:-3000}; CLOSE_IT=${CLOSE_IT:-400}; ITER2=${ITER2:-1000}
MINUTES1=${MINUTES1:-100000}; MINUTES2=${MINUTES2:-100000}; SEEDS=${SEEDS:-1 2 3}; PARALLEL=${PARALLEL:-0}
TRIALS=${TRIALS:-10}; TIME_SCALE=${TIME_SCALE:-1.0}; EXTRA1=${EXTRA1:-}; EXTRA2=${EXTRA2:-}
. "$HERE/experiments/paper_protocol.sh"
py(){ python -m "hfplp_newton.tools.$1" "${@:2}"; }
# the protocol scripts record the env step as a CUDA graph; a CPU run (a smoke test of the pipeline) steps eagerly
if [ "$DEVICE" = cpu ]; then
  EXTRA1="$EXTRA1 --set env.sim.capture_env_step=false"; EXTRA2="$EXTRA2 --set env.sim.capture_env_step=false"
fi

[ "$DEVICE" = cpu ] || py warmup --task hfplp --device "$DEVICE" --set env.disturbance.enabled=false
# stage 1
TRAIN="python -m hfplp_newton.tools.train --device $DEVICE" SEEDS=1 ENVS=$ENVS1 MAXIT=$ITER1 MINUTES=$MINUTES1 \
  EXTRA="$EXTRA1" "$HERE/experiments/stage1_paper.sh" "$LOGDIR/stage1" hfplp dreamwaq
# HFPLP's closing phase with the PD split: the stance carried by tau_ff (docs/training.md, 2026-12-25)
TRAIN="python -m hfplp_newton.tools.train --device $DEVICE" SEEDS=1 ENVS=$ENVS1 ITERS=$CLOSE_IT MINUTES=$MINUTES1 \
  NAME=closing_split025 EXTRA="--set env.actuator.pd_fraction=0.25 $EXTRA1" "$HERE/experiments/stage1_closing.sh" "$LOGDIR/stage1"
H=$(find_run "$LOGDIR/stage1/logs/hfplp" closing_split025_s1); D=$(find_run "$LOGDIR/stage1/logs/dreamwaq" paper_s1)
# the final stage-1 HFPLP: the closing with the stance odometry's speed loop (gain 1) written into its weights, faded in
# over the first second after each reset (docs/training.md, 2026-12-25 08:55); stage 2 starts from the closing itself.
# Written beside, then moved into place, so a stop leaves no half-made folder.
HL=$LOGDIR/stage1/hfplp_closing_split025_loop_fade_s1
if [ ! -d "$HL" ]; then
  rm -rf "$HL.partial"; python "$HERE/experiments/speed_feedback.py" "$H" "$HL.partial" --gain 1 --fade-in 1
  mv "$HL.partial" "$HL"
fi

# stage 2: every variant x seed, a run that exists resumed
TRAIN="python -m hfplp_newton.tools.train --device $DEVICE" SEEDS=$SEEDS ENVS=$ENVS2 MAXIT=$ITER2 MINUTES=$MINUTES2 \
  PARALLEL=$PARALLEL EXTRA="$EXTRA2" "$HERE/experiments/stage2_paper.sh" "$LOGDIR/stage2" "$H" "$D"
seeds_of(){ ls -d "$LOGDIR/stage2/$1/"*_seed* | paste -sd, -; }
groups=(); policies=(--policy "DreamWaQ=$D" --policy "HFPLP=$HL")
for v in "${STAGE2_VARIANTS[@]}"; do
  groups+=(--group "${v%%=*}=$(seeds_of "${v#*=}")"); policies+=(--policy "${v%%=*}=$(seeds_of "${v#*=}")")
done
# the plateau judged after the force ramp (curriculum_steps 4800 env steps: 200 iterations of 24 steps, 400 of 12),
# whose rising forces make the reward peak early and fall, and on the reward and the terrain level together: the
# terrain curriculum lowers the reward as it moves the robots onto harder ground
py curves "${groups[@]}" --plateau --plateau-from ramp --plateau-with terrain_level --out "$OUT/learning_curves"
py eval --device "$DEVICE" --out "$OUT" --scenario all --trials "$TRIALS" --time-scale "$TIME_SCALE" "${policies[@]}"
