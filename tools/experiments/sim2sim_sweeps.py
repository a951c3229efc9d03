"""The paper's hardware experiments (Figs. 7-9 payload and Kp, a lateral push) on the second simulator.

Every committed checkpoint is exported and driven through the deploy loop in CPU MuJoCo on the shipped
Menagerie Go2 (``hfplp-sim2sim --sweep``). The payload sweep is 0-20 kg at v_x = 1 m/s, the Kp sweep
10-40 N·m/rad at v_x = 1 m/s, and the push sweep a lateral 0-100 N for 1 s at 0.5 m/s. MuJoCo is
deterministic, so each value is one trial. Writes ``OUT/sweeps.csv`` and one PNG per sweep. With
``--only CHECKPOINT,...`` (folder names under ``checkpoints/``) only those run again; the other checkpoints keep
their rows of the ``OUT/sweeps.csv`` already there.

Usage: python tools/experiments/sim2sim_sweeps.py [OUT] [--only CHECKPOINT,...]   (OUT default docs/sim2sim)
"""

from __future__ import annotations

import os
import sys
import tempfile

CHECKPOINTS = {
    "HFPLP (rough, paper stage 1)": "hfplp_rough",
    "DreamWaQ (rough, paper stage 1)": "dreamwaq_rough",
    "HFPLP (rough, forces)": "hfplp_rough_dist",
    "DreamWaQ (rough, forces)": "dreamwaq_rough_dist",
    "HFPLP (flat)": "hfplp_flat",
    "DreamWaQ (flat)": "dreamwaq_flat",
    "DreamWaQ-FT": "dreamwaq_ft",
    "DreamWaQ-DAAC": "dreamwaq_daac",
    "HFPLP-FT": "hfplp_ft",
    "HFPLP-DAAC w/o DO": "hfplp_daac_wo_do",
    "HFPLP-DAAC": "hfplp_daac",
    "DreamWaQ (rough, odometry input)": "dreamwaq_rough_odometry",
    "DreamWaQ-FT (rough base)": "dreamwaq_ft_rough",
    "DreamWaQ-DAAC (rough base)": "dreamwaq_daac_rough",
    "HFPLP-FT (rough base)": "hfplp_ft_rough",
    "HFPLP-DAAC w/o DO (rough base)": "hfplp_daac_wo_do_rough",
    "HFPLP-DAAC (rough base)": "hfplp_daac_rough",
    "DreamWaQ-FT (rough base, seed 2)": "dreamwaq_ft_rough_s2",
    "DreamWaQ-DAAC (rough base, seed 2)": "dreamwaq_daac_rough_s2",
    "HFPLP-FT (rough base, seed 2)": "hfplp_ft_rough_s2",
    "HFPLP-DAAC w/o DO (rough base, seed 2)": "hfplp_daac_wo_do_rough_s2",
    "HFPLP-DAAC (rough base, seed 2)": "hfplp_daac_rough_s2",
    "HFPLP (rough, closing phase)": "hfplp_rough_closing",
    "HFPLP (rough, closing phase, seed 2)": "hfplp_rough_closing_s2",
    "DreamWaQ-FT (rough base, seed 3)": "dreamwaq_ft_rough_s3",
    "DreamWaQ-DAAC (rough base, seed 3)": "dreamwaq_daac_rough_s3",
    "HFPLP-FT (rough base, seed 3)": "hfplp_ft_rough_s3",
    "HFPLP-DAAC w/o DO (rough base, seed 3)": "hfplp_daac_wo_do_rough_s3",
    "HFPLP-DAAC (rough base, seed 3)": "hfplp_daac_rough_s3",
    "HFPLP (rough, closing phase with the PD split)": "hfplp_rough_split",
    "HFPLP (rough, closing phase with the PD split, seed 2)": "hfplp_rough_split_s2",
    "HFPLP (rough, paper stage 1, seed 2)": "hfplp_rough_s2",
    "DreamWaQ (rough, paper stage 1, seed 2)": "dreamwaq_rough_s2",
    "HFPLP (rough, PD split, odometry input)": "hfplp_rough_split_odo",
    "HFPLP (rough, PD split, odometry input, seed 2)": "hfplp_rough_split_odo_s2",
    "HFPLP (rough, PD split, speed loop 1)": "hfplp_rough_split_loop",
    "HFPLP (rough, PD split, speed loop 1, seed 2)": "hfplp_rough_split_loop_s2",
    "HFPLP (rough, PD split on the nominal stance zero, speed loop 1)": "hfplp_rough_split_nominal_loop",
    "HFPLP (rough, PD split on the nominal stance zero, speed loop 1, seed 2)": "hfplp_rough_split_nominal_loop_s2",
    "HFPLP (rough, paper stage 1, seed 3)": "hfplp_rough_s3",
    "HFPLP (rough, paper stage 1, seed 4)": "hfplp_rough_s4",
    "HFPLP (rough, PD split on the nominal stance zero, seed 3)": "hfplp_rough_split_s3",
    "HFPLP-DAAC (PD-split base, 197 M env steps)": "hfplp_daac_rough_split",
    "HFPLP (rough, PD split, nominal zero, speed loop 1 faded in over 1 s)": "hfplp_rough_split_nominal_loop_fade",
    "HFPLP (rough, PD split, nominal zero, speed loop 1 faded in over 1 s, seed 2)": "hfplp_rough_split_nominal_loop_fade_s2",
    "HFPLP (rough, PD split, nominal zero, speed loop 1 faded in over 1 s, seed 3)": "hfplp_rough_split_nominal_loop_fade_s3",
    "HFPLP (rough, PD split on the nominal stance zero, seed 4)": "hfplp_rough_split_s4",
    "HFPLP (rough, PD split, nominal zero, speed loop 1 faded in over 1 s, seed 4)": "hfplp_rough_split_nominal_loop_fade_s4",
    "HFPLP-DAAC (PD-split base, 197 M env steps, seed 2)": "hfplp_daac_rough_split_s2",
    "HFPLP-DAAC (PD-split base, 393 M env steps, seed 2)": "hfplp_daac_rough_split_s2_393m",
    "HFPLP-FT (PD-split base, 197 M env steps)": "hfplp_ft_rough_split",
    "HFPLP-DAAC w/o DO (PD-split base, 197 M env steps)": "hfplp_daac_wo_do_rough_split",
    "DreamWaQ-FT (rough base, 197 M env steps)": "dreamwaq_ft_rough_197m",
    "DreamWaQ-DAAC (rough base, 197 M env steps)": "dreamwaq_daac_rough_197m",
}
LABELS = {"payload": "payload [kg]", "kp": "Kp at deployment [N·m/rad] (trained at 20)", "push": "lateral push for 1 s [N]"}


def kept_rows(path: str, only: list[str]) -> list[dict]:
    """The rows of the sweeps table at ``path`` of every checkpoint not in ``only``, with their numbers as numbers
    (written back as a fresh sweep writes them).
    Raises ValueError naming a checkpoint of ``only`` that is not in ``CHECKPOINTS``."""
    from hfplp_newton.io import read_csv_rows

    unknown = [c for c in only if c not in CHECKPOINTS.values()]
    if unknown:
        raise ValueError(f"--only: {unknown} not among the checkpoints {sorted(CHECKPOINTS.values())}")
    rows = read_csv_rows(path, ["variant", "checkpoint", "sweep", "value", "vel_tracking_error_mps", "fell"],
                         hint="run sim2sim_sweeps.py without --only first")
    numeric = ("value", "vel_tracking_error_mps", "torque_limit_share", "distance_m")

    def number(k: str, v: str):  # as a fresh sweep writes it: ``fell`` an int (0 or 1), the others floats
        if v == "":
            return v
        if k == "fell":
            return int(float(v))
        return float(v) if k in numeric else v

    return [{k: number(k, v) for k, v in r.items()} for r in rows if r["checkpoint"] not in only]


def main(out: str, only: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hfplp_newton.deploy import DeploySpec, load_exported_policy
    from hfplp_newton.evaluation.common import save_csv, save_figure
    from hfplp_newton.tools.export import export
    from hfplp_newton.tools.sim2sim import SWEEPS, parse_args, run_sweep

    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "checkpoints")
    rows = kept_rows(os.path.join(out, "sweeps.csv"), only) if only else []
    with tempfile.TemporaryDirectory() as tmp:
        for name, folder in CHECKPOINTS.items():
            if only and folder not in only:
                continue
            exported = os.path.join(tmp, folder)
            export(os.path.join(root, folder), exported, ["jit"])
            args = parse_args([exported])
            spec = DeploySpec.load(os.path.join(exported, "deploy.json"))
            policy = load_exported_policy(os.path.join(exported, "policy.pt"))
            for sweep in SWEEPS:
                rows += [{"variant": name, "checkpoint": folder, **r} for r in run_sweep(args, sweep, spec, policy)]
            print(f"[sim2sim-sweeps] {name}: done", flush=True)
    os.makedirs(out, exist_ok=True)
    order = {folder: k for k, folder in enumerate(CHECKPOINTS.values())}
    rows.sort(key=lambda r: order[r["checkpoint"]])  # stable: each checkpoint's rows stay in sweep order
    save_csv(os.path.join(out, "sweeps.csv"), rows)
    for sweep in SWEEPS:
        fig, ax = plt.subplots(figsize=(9, 4))
        ax.set_prop_cycle(color=plt.cm.tab20.colors)  # one colour per checkpoint (the default cycle has 10)
        for name in CHECKPOINTS:
            pts = [r for r in rows if r["variant"] == name and r["sweep"] == sweep]
            xs, ys = [r["value"] for r in pts], [r["vel_tracking_error_mps"] for r in pts]
            (line,) = ax.plot(xs, ys, "o-", ms=3, label=name)
            fell = [(x, y) for x, y, r in zip(xs, ys, pts, strict=True) if r["fell"]]
            if fell:
                ax.plot(*zip(*fell, strict=True), "x", color=line.get_color(), ms=9)
        ax.set_xlabel(LABELS[sweep])
        ax.set_ylabel("tracking error [m/s] (x: fell)")
        ax.set_title(f"sim2sim on the shipped Menagerie Go2: {sweep} sweep")
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        save_figure(fig, os.path.join(out, f"sweep_{sweep}.png"))
    print(f"[sim2sim-sweeps] wrote {out}/sweeps.csv and sweep_*.png")
    return 0


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", default="docs/sim2sim")
    parser.add_argument("--only", default="", help="comma-separated checkpoint folders to run again")
    a = parser.parse_args()
    try:
        sys.exit(main(a.out, [c for c in a.only.split(",") if c]))
    except (OSError, ValueError) as e:
        parser.error(str(e))
