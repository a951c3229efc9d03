"""Markdown report of the experiments: one section per experiment, its table and figures."""

from __future__ import annotations

import datetime
import os

from ..io import atomic_write_text
from .metrics import __doc__ as METRICS_DOC

__all__ = ["markdown_table", "write_report"]

SEED_STD = "_seed_std"
"""Suffix of a column's standard deviation over training seeds (``evaluation.seeds``): shown as mean ± std."""


def markdown_table(rows: list[dict]) -> str:
    if not rows:
        return "_no rows: none of the variants this experiment needs was given_\n"
    keys = [k for k in rows[0] if not k.endswith(SEED_STD)]
    lines = ["| " + " | ".join(keys) + " |", "| " + " | ".join("---" for _ in keys) + " |"]
    for row in rows:
        cells = [_fmt(row.get(k)) + (f" ± {_fmt(row[k + SEED_STD])}" if k + SEED_STD in row else "") for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.3f}" if abs(value) < 1e4 else f"{value:.3g}"
    return str(value)


def _policy_lines(policies: dict[str, str]) -> list[str]:
    """One line per variant with its checkpoints (comma-separated, one per training seed). Where variants have
    different seed counts, each line says its count: a variant trained once takes part in every seed's experiment
    (``evaluation.seeds.per_seed_experiments``), so its values repeat and show no ± in the tables."""
    counts = {name: len(path.split(",")) for name, path in policies.items()}
    if len(set(counts.values())) == 1:
        return [f"- **{name}**: `{path}`" for name, path in policies.items()]
    return [f"- **{name}** ({counts[name]} training seed{'s' if counts[name] > 1 else ''}"
            + ("; the same checkpoint in every seed's experiment" if counts[name] == 1 else "") + f"): `{path}`"
            for name, path in policies.items()]


def write_report(exp, results: list[dict]) -> str:
    """Write ``report.md`` into ``exp.out_dir`` (figure links relative to it); returns its path."""
    lines = [
        "# HFPLP-DAAC experiments in simulation",
        "",
        f"Generated {datetime.datetime.now():%Y-%m-%d %H:%M} on `{exp.device}` with {exp.trials} trials per condition"
        + (f" and trials shortened x{exp.time_scale}" if exp.time_scale != 1.0 else "") + ".",
        "",
        "Policies:",
        "",
        *_policy_lines(exp.policies),
        "",
        "## Metrics",
        "",
        METRICS_DOC.strip().split("\n\n", 1)[1],
        "",
    ]
    for result in results:
        lines += [f"## {result['title']}", "", markdown_table(result["table"])]
        for fig in result["figures"]:
            rel = os.path.relpath(fig, exp.out_dir)
            lines += [f"![{os.path.basename(fig)}]({rel})", ""]
        if result.get("csv"):
            lines += ["Data: " + ", ".join(f"`{os.path.relpath(c, exp.out_dir)}`" for c in result["csv"]), ""]
    path = os.path.join(exp.out_dir, "report.md")
    atomic_write_text(path, "\n".join(lines))
    return path
