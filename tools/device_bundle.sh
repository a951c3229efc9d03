#!/usr/bin/env bash
# Build .device/, the git-ignored folder every device call carries (docs/gpu_runbook.md), on a fresh
# checkout of this CPU machine: the shared GPU-side packages (../shared/device), usd-core and
# newton-usd-schemas for the GPU's Python 3.12, the Warp kernel cache compiled ahead of time for the
# H100/H200 (hfplp-warmup --arch 90, about 4.5 min on 2 cores: 66 modules, the tile kernels also at the block sizes
# their launches ask for), and the committed rough-terrain HFPLP
# as the stage-2 check's base (.device/base). What is already there is kept: delete a file to rebuild it.
#
# Usage: tools/device_bundle.sh [SHARED_DEVICE_DIR]   (default: ../shared/device)
set -euo pipefail
cd "$(dirname "$0")/.."
SHARED=${1:-../shared/device}
for f in site.tar.xz install.sh; do
  [ -f "$SHARED/$f" ] || { echo "device_bundle: no $SHARED/$f (the shared GPU bundle)" >&2; exit 2; }
done
D=.device; mkdir -p $D/wheels $D/base
for f in site.tar.xz install.sh; do [ -f $D/$f ] || cp "$SHARED/$f" $D/; done
WHEEL_ARGS=(--no-deps --only-binary=:all: --python-version 3.12 --platform manylinux_2_28_x86_64)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT   # removed on failure too
if [ ! -f $D/usd.tar.xz ]; then   # usd-core as a tar.xz of its installed files: 18 MB instead of 30
  pip download -q "${WHEEL_ARGS[@]}" -d "$tmp" "usd-core>=25.5,<26.9"
  python -m zipfile -e "$tmp"/usd_core-*.whl "$tmp/usd"
  tar -cf - -C "$tmp/usd" . | xz -T0 -6 > $D/usd.tar.xz.part && mv $D/usd.tar.xz.part $D/usd.tar.xz
fi
ls $D/wheels/newton_usd_schemas-*.whl > /dev/null 2>&1 || pip download -q "${WHEEL_ARGS[@]}" -d $D/wheels newton-usd-schemas
if [ ! -f $D/warp_cache.tar.xz ]; then
  version=$(python -c "import warp; print(warp.config.version)")
  hfplp-warmup --task hfplp --arch 90 --cache-dir "$tmp/warp/$version" --set env.disturbance.enabled=false
  tar -cJf $D/warp_cache.tar.xz.part -C "$tmp" warp && mv $D/warp_cache.tar.xz.part $D/warp_cache.tar.xz
fi
[ -d $D/base/hfplp_rough_dist ] || cp -r checkpoints/hfplp_rough_dist $D/base/
du -sh $D
