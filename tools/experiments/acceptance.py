#!/usr/bin/env python3
"""Judge a stage-1 run's check CSVs (tools/experiments/stage1_checks.sh) against the issues' targets.

Prints one line per criterion and writes CHECKS_DIR/acceptance.json; exits 0 when every judged
criterion is met, 1 when one is not, 2 on a missing or malformed CSV.

Usage: tools/experiments/acceptance.py CHECKS_DIR
"""

import os
import sys

from hfplp_newton.evaluation.acceptance import judge_stage1
from hfplp_newton.io import atomic_write_json


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    try:
        verdict = judge_stage1(argv[0])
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
    print(f"[acceptance] iteration {verdict['iteration']}, first walking iteration {walked}: "
          f"{'ACCEPTED' if verdict['accepted'] else 'not accepted'}")
    atomic_write_json(os.path.join(argv[0], "acceptance.json"), verdict)
    return 0 if verdict["accepted"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
