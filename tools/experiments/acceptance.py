#!/usr/bin/env python3
"""Judge a stage-1 run's check CSVs (tools/experiments/stage1_checks.sh) against the issues' targets.

Prints one line per criterion and writes CHECKS_DIR/acceptance.json; exits 0 when every judged
criterion is met, 1 when one is not, 2 on a missing or malformed CSV. With the run's PROGRESS_CSV, the verdict also
sums the walk and stance targets up over the kept checkpoints from the run's reward plateau on (``hfplp-curves
--plateau``'s rule; ``from_plateau`` in acceptance.json), or says that the run has no plateau yet.

Usage: tools/experiments/acceptance.py CHECKS_DIR [PROGRESS_CSV]
"""

import os
import sys

from hfplp_newton.evaluation.acceptance import from_plateau, judge_stage1
from hfplp_newton.io import atomic_write_json, read_csv_rows


def plateau_of(progress_csv: str) -> tuple[int | None, str]:
    """(the reward plateau's iteration, "") of a run's progress, or (None, why there is none)."""
    from hfplp_newton.tools.curves import plateau_iteration

    rows = read_csv_rows(progress_csv, ["iteration", "mean_reward"])
    try:
        at = plateau_iteration([float(r["mean_reward"] or "nan") for r in rows])
    except ValueError as e:
        return None, str(e)
    return int(float(rows[at]["iteration"])), ""


def main(argv: list[str]) -> int:
    if len(argv) not in (1, 2):
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    try:
        verdict = judge_stage1(argv[0])
        if len(argv) == 2:
            verdict["from_plateau"] = from_plateau(verdict["checkpoints"], *plateau_of(argv[1]))
    except (FileNotFoundError, ValueError) as e:
        print(e, file=sys.stderr)
        return 2
    for c in verdict["criteria"]:
        mark = ("met" if c["met"] else "NOT met") if c["judged"] else "reported"
        print(f"[acceptance] {c['name']:24s} {c['value']:8.3f}  target {c['op']} {c['target']:g}  {mark}")
    first, wall = verdict["first_walking_iteration"], verdict["first_walking_wall_time_s"]
    walked = "none" if first is None else f"{first} ({wall:.0f} s of training)"
    at = verdict["first_accepted_iteration"]
    if at is not None:
        print(f"[acceptance] walk and stance targets first met at iteration {at} "
              f"({verdict['first_accepted_wall_time_s']:.0f} s of training)")
    late = verdict.get("from_plateau")
    if late and late["plateau_iteration"] is None:
        print(f"[acceptance] no reward plateau yet ({late['reason']}): not judged at a plateau")
    elif late and not late["kept"]:
        print(f"[acceptance] no kept checkpoint from the plateau (iteration {late['plateau_iteration']}) on")
    elif late:
        print(f"[acceptance] from the plateau (iteration {late['plateau_iteration']}) on: {late['meeting']} of "
              f"{late['kept']} kept checkpoints meet the walk and stance targets; walk error "
              f"{late['walk_error_mean_mps']:.3f} ± {late['walk_error_std_mps']:.3f} m/s")
    print(f"[acceptance] iteration {verdict['iteration']}, first walking iteration {walked}: "
          f"{'ACCEPTED' if verdict['accepted'] else 'not accepted'}")
    atomic_write_json(os.path.join(argv[0], "acceptance.json"), verdict)
    return 0 if verdict["accepted"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
