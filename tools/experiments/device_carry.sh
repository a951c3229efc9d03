#!/usr/bin/env bash
# Before and after a device call (docs/gpu_runbook.md): the working tree (tracked and untracked-not-ignored files)
# travels with every call, and with the carried paths it must stay under the device's 64 MiB. No device stage
# reads checkpoints/ or docs/ (the bases come from .device/base, stage 2 from logs/s2), so they wait in ASIDE
# (default /tmp/aside) while the call runs.
#
#   tools/experiments/device_carry.sh aside [CARRY ...]   move checkpoints/ and docs/ aside, print the sizes;
#                                                         exit 2 (after moving them back) if still over the limit
#   tools/experiments/device_carry.sh back                move them back; refuses to overwrite anything in the tree
#   tools/experiments/device_carry.sh size [CARRY ...]    print the tree's and the carried paths' bytes against the limit
set -euo pipefail
cd "$(dirname "$0")/../.."
ASIDE=${ASIDE:-/tmp/aside}
LIMIT=$((64 * 1024 * 1024))
MOVED=(checkpoints docs)

size() {  # CARRY...: the bytes a call would carry, and exit 2 over the limit
  local tree carried=0 p total
  # tracked files moved aside are still listed: du skips them (and says so to /dev/null)
  tree=$(git ls-files -co --exclude-standard -z | xargs -0 -r du -b 2>/dev/null | awk '{s += $1} END {print s + 0}' || true)
  for p in "$@"; do
    [ -e "$p" ] || { echo "device_carry: no path $p to carry" >&2; return 2; }
    carried=$((carried + $(du -sb "$p" | cut -f1)))
  done
  total=$((tree + carried))
  echo "device_carry: tree $tree B + carried $carried B = $total B of $LIMIT B ($((100 * total / LIMIT)) %)"
  [ "$total" -le "$LIMIT" ] || { echo "device_carry: over the 64 MiB a call carries" >&2; return 2; }
}

back() {
  local p
  for p in "${MOVED[@]}"; do
    [ -e "$ASIDE/$p" ] || continue
    if [ -e "$p" ]; then echo "device_carry: $p is in the tree and in $ASIDE; left both as they are" >&2; return 2; fi
    mv "$ASIDE/$p" "$p"
  done
  echo "device_carry: back from $ASIDE: ${MOVED[*]}"
}

case ${1:-} in
  aside)
    shift
    mkdir -p "$ASIDE"
    for p in "${MOVED[@]}"; do
      if [ -e "$ASIDE/$p" ]; then echo "device_carry: $ASIDE/$p exists (an earlier call's?); run 'back' first" >&2; exit 2; fi
    done
    for p in "${MOVED[@]}"; do [ -e "$p" ] && mv "$p" "$ASIDE/$p"; done
    echo "device_carry: aside in $ASIDE: ${MOVED[*]}"
    size "$@" || { back; exit 2; }
    ;;
  back) back ;;
  size) shift; size "$@" ;;
  *) echo "usage: device_carry.sh aside|back|size [CARRY ...]" >&2; exit 2 ;;
esac
