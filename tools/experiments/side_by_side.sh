#!/usr/bin/env bash
# Several independent training runs side by side on one GPU (issue 19 item 4: seeds of a variant at
# once): N hfplp-train processes, each its own seed, env-step graph, rough terrain with the random
# forces. Prints and writes OUT/side_by_side_N.json: each run's env-steps/s (the median of its
# iterations from the 5th on, when every process is past its build and graph capture) and their sum,
# the card's total. Compare with N=1 in the same call.
#
# Usage: tools/experiments/side_by_side.sh OUT N [ENVS] [ITERS] [TASK]
#   e.g. for n in 1 5 15; do tools/experiments/side_by_side.sh /tmp/sbs $n 4096 30; done
#   (env: SETS, default the env-step graph; a CPU smoke run: SETS="--device cpu --set env.terrain.kind=plane")
set -euo pipefail
# shellcheck disable=SC2086
OUT=${1:?usage: side_by_side.sh OUT N [ENVS] [ITERS] [TASK]}; N=${2:?N}; ENVS=${3:-4096}; ITERS=${4:-30}
TASK=${5:-hfplp}; SETS=${SETS:---set env.sim.capture_env_step=true}
mkdir -p "$OUT/n$N"
for seed in $(seq 1 "$N"); do
  hfplp-train --task "$TASK" --num-envs "$ENVS" --max-iterations "$ITERS" --seed "$seed" --no-tensorboard \
    --logdir "$OUT/n$N" --run-name "s$seed" --set env.disturbance.enabled=true --set train.save_interval=100000 \
    $SETS > "$OUT/n$N/s$seed.log" 2>&1 &
done
wait
python3 - "$OUT" "$N" "$ENVS" <<'EOF'
import glob, json, statistics, sys
from hfplp_newton.rl.logging import read_progress
out, n, envs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
runs = {}
for path in sorted(glob.glob(f"{out}/n{n}/*/*/progress.csv")):
    rows = read_progress(path)[4:]
    if rows:
        runs[path] = statistics.median(r["steps_per_s"] for r in rows)
result = {"runs": n, "num_envs": envs, "finished": len(runs), "per_run_env_steps_per_s": sorted(runs.values()),
          "total_env_steps_per_s": round(sum(runs.values()))}
print(json.dumps(result))
with open(f"{out}/side_by_side_{n}.json", "w") as f:
    json.dump(result, f, indent=1)
EOF
