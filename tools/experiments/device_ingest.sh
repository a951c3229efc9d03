#!/usr/bin/env bash
# Unpack what one device call (tools/experiments/device_stage1_call.sh) brought back, so the next call
# resumes from it: the Warp kernel cache into .device/warp_cache.tar.xz, the stage-1 logs and latest
# checkpoints into .device/s1 (carried to the next call), the tf32ab stage's runs into .device/ab/, the kept slim
# checkpoints into logs/kept/, stage 2
# into logs/s2/ (and its unfinished runs into checkpoints/unfinished, tools/experiments/unfinished_runs.py), and the
# call's logs into DEST (with the kernel cache it replaced, and the stage-1 logs it replaced as DEST/s1.replaced).
#
# Usage: tools/experiments/device_ingest.sh FILES_AT [DEST]   (DEST default: logs/device/<UTC time>)
set -euo pipefail
F=${1:?usage: device_ingest.sh FILES_AT [DEST]}
cd "$(dirname "$0")/../.."
[ -d "$F" ] || { echo "device_ingest: no folder $F" >&2; exit 2; }
DEST=${2:-logs/device/$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$DEST"
if [ -f "$F/call_logs.tar" ]; then
  tar -xf "$F/call_logs.tar" -C "$DEST"
  cat "$DEST/call_logs/gpu.txt" 2>/dev/null || true
fi
if [ -f "$F/warp_cache.tar.xz" ]; then   # the replaced cache stays in DEST
  [ -f .device/warp_cache.tar.xz ] && cp .device/warp_cache.tar.xz "$DEST/warp_cache.replaced.tar.xz"
  cp "$F/warp_cache.tar.xz" .device/warp_cache.tar.xz
fi
# restore_latest ROOT TXT...: each <name>_latest.pt the call brought back, to ROOT/<its device path less /tmp/>
# (<name>_latest.txt names /tmp/s1/logs/<task>/<run>/model_N.pt or /tmp/s2/<task>/<run>/model_N.pt), with the
# <name>_config.json and <name>_progress.csv the call's logs hold beside it (the tf32ab stage's) as the run's own
restore_latest() {
  local root=$1 txt t dst part; shift
  for txt in "$@"; do
    t=$(basename "$txt" _latest.txt)
    [ -f "$txt" ] && [ -f "$F/${t}_latest.pt" ] || continue
    dst=$root/$(sed 's|^/tmp/||' "$txt"); mkdir -p "$(dirname "$dst")" && cp "$F/${t}_latest.pt" "$dst"
    for part in config.json progress.csv; do
      if [ -f "${txt%_latest.txt}_$part" ]; then cp "${txt%_latest.txt}_$part" "$(dirname "$dst")/$part"; fi
    done
    echo "$t -> $dst"
  done
}
if [ -f "$F/s1_logs.tar" ]; then
  [ -d .device/s1 ] && mv .device/s1 "$DEST/s1.replaced"
  tar -xf "$F/s1_logs.tar" -C .device/
  s1=()  # <task>_<run name>_latest.txt (earlier: <task>_latest.txt); stage 2's s2_* ones below
  for txt in "$DEST"/call_logs/*_latest.txt; do case $(basename "$txt") in s2_*|ab_*) ;; *) s1+=("$txt") ;; esac; done
  restore_latest .device "${s1[@]}"
  # a run this call did not train keeps the checkpoint it had (a call brings back only the runs it trained)
  if [ -d "$DEST/s1.replaced/logs" ]; then
    for run in "$DEST"/s1.replaced/logs/*/*/; do
      rel=${run#"$DEST"/s1.replaced/}; now=.device/s1/$rel
      [ -d "$now" ] && ! ls "$now"model_*.pt > /dev/null 2>&1 || continue
      cp "$run"model_*.pt "$now" 2>/dev/null && echo "kept $(ls "$now" | grep '^model_' | tr '\n' ' ')in $now"
    done
  fi
fi
# stage 2 (the s2train stage): its logs, with the DAAC runs' bases, and the newest checkpoint of each run, into
# logs/s2/<task>/<run>/ (carry ["logs/s2"] on a warm call, and its s2train stage resumes them)
if [ -f "$F/s2_logs.tar" ]; then
  mkdir -p logs && tar -xf "$F/s2_logs.tar" -C logs
  restore_latest logs "$DEST"/call_logs/s2_*_latest.txt
  # each run keeps its newest checkpoint alone, so that logs/s2 stays small enough to carry to a resuming call (older
  # ones move to DEST/s2.replaced/<task>/<run>/)
  for run in logs/s2/*/*/; do
    older=$(ls -v "$run"model_*.pt 2>/dev/null | head -n -1)
    [ -n "$older" ] || continue
    rel=${run#logs/s2/}; mkdir -p "$DEST/s2.replaced/$rel"
    # shellcheck disable=SC2086
    mv $older "$DEST/s2.replaced/$rel" && echo "older checkpoints of $run -> $DEST/s2.replaced/$rel"
  done
  # logs/ does not outlive the checkout: the unfinished runs' resumable state goes where a new checkout finds it
  # (commit checkpoints/unfinished; unfinished_runs.py restore brings it back)
  python3 tools/experiments/unfinished_runs.py save logs/s2
fi
# the tf32ab stage's runs (HFPLP stage 1 from scratch): the newest checkpoint of each with its config and progress, a
# run folder in .device/ab/<arm>/logs/hfplp/<run>/ like those of .device/s1 (to close one: copy the folder into
# .device/s1/logs/hfplp/ and carry .device/s1)
restore_latest .device "$DEST"/call_logs/ab_*_latest.txt
# the stage-1 runs this call trained that stopped short of their last iteration keep their resumable state where a
# new checkout finds it (checkpoints/unfinished; a run kept slim only cannot resume and is said so)
if [ -f "$F/s1_logs.tar" ] || ls "$DEST"/call_logs/ab_*_latest.txt > /dev/null 2>&1; then
  roots=(); for r in .device/s1/logs .device/ab; do if [ -d "$r" ]; then roots+=("$r"); fi; done
  if [ ${#roots[@]} -gt 0 ]; then python3 tools/experiments/unfinished_runs.py save "${roots[@]}"; fi
fi
# the kept checkpoints (slim) beside their run's config and progress, for the walk test of every one:
# logs/kept/<task>/<run>/ (tools/experiments/stage1_checks.sh logs/kept/<task>/<run> OUT)
for k in "$F"/kept_*.tar; do
  [ -f "$k" ] || continue
  mkdir -p logs/kept && tar -xf "$k" -C logs/kept
  for run in $(tar -tf "$k" | xargs -n1 dirname | sort -u); do
    cp .device/s1/logs/"$run"/config.json .device/s1/logs/"$run"/progress.csv logs/kept/"$run"/ 2>/dev/null || true
    echo "kept checkpoints -> logs/kept/$run ($(ls logs/kept/"$run" | grep -c '^model_') in all)"
  done
done
echo "logs in $DEST"
