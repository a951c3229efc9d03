# The paper's training protocol as hfplp-train arguments; sourced by stage1_paper.sh and tools/reproduce.sh.
# Since 2026-12-20 these are also the defaults of configs/hfplp.toml (and DreamWaQ's four terms, which
# configs/dreamwaq.toml inherits); the runs spell them out so that they stay what they were run with.
#   PAPER_REWARDS  DreamWaQ's four further terms at their paper weights (every task)
#   HFPLP_TRACKING the joint-tracking term at -0.2, on the policy's mean action
#   HFPLP_TERMS    HFPLP_TRACKING with tau_ff zeroed at the stance torques (the HFPLP family: its DAAC bases
#                  and fine-tunes need the same tau_ff zero)
#   HFPLP_ACTIONS  action_rate and smoothness on the policy's mean action (the HFPLP family): on the sampled
#                  action, the paper's form, a stage 1 from scratch has its summed reward clipped at zero on
#                  every step and its action std runs away (1.0 -> 8.8 in 1788 iterations on the GPU;
#                  docs/training.md, 2026-12-20 morning)
#   STAGE2_VARIANTS the paper's five stage-2 variants as LABEL=FOLDER (the label the figures print, the folder of its
#                  runs and checkpoints), in the order of the paper's tables
# paper_args TASK prints the arguments of TASK; base_split_args TASK BASE those a task on an HFPLP base needs for its
# PD split. find_run and train_run are the protocol scripts' way to resume.
PAPER_REWARDS="--set env.rewards.weights.base_height=-1.0 --set env.rewards.weights.smoothness=-0.01
               --set env.rewards.weights.power_distribution=-1e-5 --set env.rewards.weights.foot_clearance=-0.01"
HFPLP_TRACKING="--set env.rewards.weights.joint_tracking=-0.2 --set env.rewards.joint_tracking_target=\"mean\""
HFPLP_TERMS="$HFPLP_TRACKING --set env.actuator.feedforward_offset=\"stance\""
HFPLP_ACTIONS="--set env.rewards.action_terms_target=\"mean\""
STAGE2_VARIANTS=("DreamWaQ-FT=dreamwaq_ft" "DreamWaQ-DAAC=dreamwaq_daac" "HFPLP-FT=hfplp_ft"
                 "HFPLP-DAAC w/o DO=hfplp_daac_wo_do" "HFPLP-DAAC=hfplp_daac")
paper_args() { case "$1" in hfplp*) echo "$PAPER_REWARDS $HFPLP_TERMS $HFPLP_ACTIONS" ;; *) echo "$PAPER_REWARDS" ;; esac; }

# WARMUP: the first iterations of a fine-tune that train a fresh critic alone (train.critic_warmup_iterations): the
# seed-2 stage-1 bases are actor-only slim checkpoints
WARMUP=${WARMUP:-20}
base_split_args() {  # TASK BASE: the HFPLP base's PD split (env.actuator.pd_fraction), which an HFPLP variant's env
  # applies too (BASE: a run folder or a checkpoint in one; a run that resumes reads its own config, and a call that only
  # resumes may carry no base: then nothing)
  case "$1" in hfplp_*) ;; *) return 0 ;; esac
  local dir=$2; [ -d "$dir" ] || dir=$(dirname "$2")
  [ -f "$dir/config.json" ] || return 0
  python3 -c 'import json, sys
a = json.load(open(sys.argv[1]))["env"]["actuator"].get("pd_fraction", 1.0)
print(f"--set env.actuator.pd_fraction={a}" if a != 1.0 else "")' "$dir/config.json"
}
# find_run DIR SUFFIX: the newest run folder DIR/<date>_SUFFIX that holds a checkpoint, if there is one (a run that
# failed before its first checkpoint left a folder that cannot be resumed)
find_run() {
  local d
  for d in $(ls -d "$1/"*"_$2" 2>/dev/null | sort -r); do
    if compgen -G "$d/model_*.pt" > /dev/null; then echo "$d"; return 0; fi
  done
  return 0
}
# train_run LOG DIR SUFFIX ARGS...: resume the run DIR/<date>_SUFFIX when it exists, else start one with ARGS
# ($TRAIN ARGS); either way to MAXIT iterations or MINUTES of wall time, with EXTRA last, printing to LOG
train_run() {
  local log=$1 run; run=$(find_run "$2" "$3"); shift 3
  if [ -n "$run" ]; then set -- --resume "$run"; fi
  # shellcheck disable=SC2086
  $TRAIN "$@" --max-iterations "$MAXIT" --max-minutes "$MINUTES" --no-tensorboard $EXTRA > "$log" 2>&1
}
