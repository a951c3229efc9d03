#!/usr/bin/env bash
# Unpack what one device call (tools/experiments/device_stage1_call.sh) brought back, so the next call
# resumes from it: the Warp kernel cache into .device/warp_cache.tar.xz, the stage-1 logs and latest
# checkpoints into .device/s1 (carried to the next call), and the call's logs into DEST (with the
# kernel cache it replaced, and the stage-1 logs it replaced as DEST/s1.replaced).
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
if [ -f "$F/s1_logs.tar" ]; then
  [ -d .device/s1 ] && mv .device/s1 "$DEST/s1.replaced"
  tar -xf "$F/s1_logs.tar" -C .device/
  for t in hfplp dreamwaq; do
    txt="$DEST/call_logs/${t}_latest.txt"
    [ -f "$txt" ] && [ -f "$F/${t}_latest.pt" ] || continue
    src=$(cat "$txt")              # /tmp/s1/logs/<task>/<run>/model_N.pt on the device
    dst=.device/${src#/tmp/}
    mkdir -p "$(dirname "$dst")" && cp "$F/${t}_latest.pt" "$dst"
    echo "$t -> $dst"
  done
fi
echo "logs in $DEST"
