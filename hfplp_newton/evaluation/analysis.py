"""Fig. 10 (t-SNE of DAAC's compensation torques under pulls) and Fig. 11 (terrain traversal with payload)."""

from __future__ import annotations

import numpy as np
import torch

from ..terrain import TERRAIN_TYPES
from .common import Experiment, block_stats, pyplot, save_csv, save_figure
from .metrics import absolute_tracking_error
from .rollout import run_trial

__all__ = ["knn_accuracy", "terrain_traversal", "tsne", "tsne_actions"]


def tsne(x: np.ndarray, perplexity: float = 30.0, iterations: int = 500, seed: int = 0) -> np.ndarray:
    """Exact t-SNE (van der Maaten and Hinton 2008) to 2-D, in torch; fine for a few thousand points."""
    g = torch.Generator().manual_seed(seed)
    x = torch.as_tensor(x, dtype=torch.float64)
    n = x.shape[0]
    d2 = torch.cdist(x, x).square()
    # per-point Gaussian widths by bisection on the entropy, to match the perplexity
    target = np.log(perplexity)
    beta = torch.ones(n, dtype=torch.float64)
    lo, hi = torch.zeros(n, dtype=torch.float64), torch.full((n,), np.inf, dtype=torch.float64)
    eye = torch.eye(n, dtype=torch.bool)
    for _ in range(60):
        p = torch.exp(-d2 * beta[:, None]).masked_fill(eye, 0.0)
        s = p.sum(1, keepdim=True).clamp_min(1e-300)
        h = torch.log(s.squeeze(1)) + beta * (d2 * p).sum(1) / s.squeeze(1)
        too_flat = h > target
        lo = torch.where(too_flat, beta, lo)
        hi = torch.where(too_flat, hi, beta)
        beta = torch.where(torch.isinf(hi), beta * 2.0, (lo + hi) / 2.0)
    p = p / s
    p = ((p + p.T) / (2.0 * n)).clamp_min(1e-12)
    y = torch.randn(n, 2, generator=g, dtype=torch.float64) * 1e-4
    velocity = torch.zeros_like(y)
    for it in range(iterations):
        exaggeration = 12.0 if it < 100 else 1.0
        num = 1.0 / (1.0 + torch.cdist(y, y).square())
        num = num.masked_fill(eye, 0.0)
        q = (num / num.sum()).clamp_min(1e-12)
        w = (exaggeration * p - q) * num
        grad = 4.0 * (torch.diag(w.sum(1)) - w) @ y
        velocity = (0.5 if it < 250 else 0.8) * velocity - 200.0 * grad
        y = y + velocity
        y = y - y.mean(0)
    return y.numpy()


def knn_accuracy(points: np.ndarray, labels: np.ndarray, k: int = 5) -> float:
    """Leave-one-out k-nearest-neighbour accuracy: how separable the labelled clusters are."""
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    neighbours = np.argsort(d, axis=1)[:, :k]
    votes = labels[neighbours]
    predicted = np.array([np.bincount(v, minlength=labels.max() + 1).argmax() for v in votes])
    return float((predicted == labels).mean())


DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


def tsne_actions(exp: Experiment) -> dict:
    """Fig. 10: t-SNE of DAAC actions while walking along +-x, +-y and dragged back by a 40 N pull."""
    plt = pyplot()
    table, figures, rows = [], [], []
    for name in exp.available(("HFPLP-DAAC", "DreamWaQ-DAAC", "HFPLP-DAAC w/o DO")):
        ev = exp.load(name, len(DIRECTIONS))
        dirs = torch.tensor(list(DIRECTIONS.values()))
        ev.base.sim.disturbance.pull[:] = torch.cat([-40.0 * dirs, torch.zeros(len(dirs), 1)], 1)
        speed = 0.8
        seconds = exp.seconds(8.0)
        cmds = torch.cat([speed * dirs, torch.zeros(len(dirs), 1)], 1)  # each env walks its own direction
        tr = run_trial(ev, seconds, lambda t: cmds, record={"dtau": lambda e: e.base.sim.actuator.delta_tau})
        start = int(0.25 * len(tr.time))  # after the transient
        dtau, alive = tr.extra["dtau"][start:], tr.alive[start:]
        # up to 150 points per direction, before any fall (a fallen robot's torques are not a response to the pull)
        takes = [np.flatnonzero(alive[:, k]) for k in range(len(DIRECTIONS))]
        takes = [t[np.linspace(0, len(t) - 1, min(len(t), 150)).astype(int)] if len(t) else t for t in takes]
        x = np.concatenate([dtau[t, k] for k, t in enumerate(takes)])
        labels = np.concatenate([np.full(len(t), k) for k, t in enumerate(takes)])
        if len(x) < 10:
            table.append({"variant": name, "points": len(x), "knn5_accuracy": float("nan"), "chance": 0.25})
            continue
        emb = tsne(x, perplexity=min(30.0, max(len(x) / 5, 2.0)), seed=exp.seed)
        acc = knn_accuracy(emb, labels)
        table.append({"variant": name, "points": len(x), "knn5_accuracy": round(acc, 3), "chance": 0.25})
        fig, ax = plt.subplots(figsize=(5, 5))
        for k, key in enumerate(DIRECTIONS):
            sel = labels == k
            ax.scatter(emb[sel, 0], emb[sel, 1], s=6, label=f"walk {key}, pulled back")
        ax.set_title(f"{name}: t-SNE of delta_tau")
        ax.legend(fontsize=7)
        figures.append(save_figure(fig, exp.path(f"tsne_{name.lower().replace(' ', '_').replace('/', '')}.png")))
        rows += [{"variant": name, "direction": list(DIRECTIONS)[labels[i]], "x": float(emb[i, 0]), "y": float(emb[i, 1])}
                 for i in range(len(x))]
    return {"title": "t-SNE of DAAC compensation torques under pulls (Fig. 10)", "table": table, "figures": figures,
            "csv": [save_csv(exp.path("tsne.csv"), rows)]}


TRAVERSE_FRACTION = 0.5
"""A trial traverses its terrain when it covers this share of the commanded distance without falling."""


def terrain_traversal(exp: Experiment) -> dict:
    """Fig. 11: traversal rate, success rate and ATE per terrain type at medium difficulty, carrying 5 kg.

    SR alone would count a robot that stands still in front of a step as a success; the traversal
    rate asks for progress too: no fall and ``TRAVERSE_FRACTION`` of the commanded distance covered.
    """
    plt = pyplot()
    types = list(TERRAIN_TYPES)
    n = exp.trials * len(types)
    extra = [
        "env.terrain.num_rows=3",
        f"env.terrain.num_cols={len(types)}",
        "env.terrain.proportions={" + ", ".join(f"{t} = 1.0" for t in types) + "}",
        "env.terrain.curriculum=false",
    ]
    table = []
    fig, ax = plt.subplots(figsize=(9, 4))
    names = exp.available()
    width = 0.8 / max(len(names), 1)
    for i, name in enumerate(names):
        ev = exp.load(name, n, terrain="heightfield", extra=extra)
        cur = ev.base.curriculum
        cur.levels[:] = 1  # the middle of three rows: difficulty 0.5
        cur.types[:] = torch.arange(n, device=cur.types.device) // exp.trials
        ev.base.sim.set_payload(torch.full((n,), 5.0))
        speed, seconds = 0.6, exp.seconds(8.0)
        tr = run_trial(ev, seconds, lambda t: (speed, 0.0, 0.0))
        ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
        progress = np.linalg.norm(tr.base_pos[-1, :, :2] - tr.base_pos[0, :, :2], axis=-1)
        crossed = ~tr.fell & (progress >= TRAVERSE_FRACTION * speed * seconds)
        block = []
        for k, kind in enumerate(ev.base.sim.terrain.col_types):
            sl = slice(k * exp.trials, (k + 1) * exp.trials)
            block.append({"variant": name, "terrain": kind, "traversal_rate": float(crossed[sl].mean()),
                          "progress_m": round(float(progress[sl].mean()), 2), **block_stats(ate, tr.fell, k, exp.trials)})
        table += block
        ax.bar(np.arange(len(block)) + i * width, [r["traversal_rate"] for r in block], width, label=name)
    ax.set_xticks(np.arange(len(types)) + 0.4 - width / 2, types, rotation=20)
    ax.set_ylabel(f"traversal rate (5 kg; no fall, >= {TRAVERSE_FRACTION:.0%} of the distance)")
    ax.legend(fontsize=7)
    return {"title": "Terrain traversal with a 5 kg payload (Fig. 11)", "table": table,
            "figures": [save_figure(fig, exp.path("terrain_traversal.png"))],
            "csv": [save_csv(exp.path("terrain_traversal.csv"), table)]}
