"""Evaluation over training seeds: one experiment per seed, their tables joined as mean ± std.

A variant trained with several seeds is evaluated once per seed's checkpoint, every seed on the same
evaluation seed, trials and commands. The k-th experiment takes the k-th checkpoint of every variant,
so each experiment's table has the same rows in the same order; :func:`join_seed_tables` joins them
row by row: a column whose value is the same in every seed (the variant, a payload, a condition)
stays as it is, a numeric one that differs becomes its mean and standard deviation over the seeds
(NaN entries, e.g. the ATE of a condition where a seed's trials all fell, are left out).
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from .common import Experiment, mean_std
from .report import SEED_STD

__all__ = ["join_seed_tables", "per_seed_experiments", "seed_mean_std", "seed_rows"]


def per_seed_experiments(exp: Experiment, seeds: dict[str, list[str]]) -> list[Experiment]:
    """One :class:`Experiment` per training seed, writing into ``<out>/seed_<k>`` (k from 1).

    Args:
        exp: The evaluation's settings; its ``policies`` are ignored.
        seeds: Variant -> checkpoints, one per training seed: N for every variant, or one for a
            variant trained once (a stage-1 base), which then takes part in every seed's experiment.

    Raises:
        ValueError: If variants list different numbers of checkpoints other than one.
    """
    counts = {name: len(paths) for name, paths in seeds.items()}
    n = max(counts.values())
    if any(c not in (1, n) for c in counts.values()):
        raise ValueError(f"--policy: every variant needs the same number of checkpoints (seeds), or one, got {counts}")
    return [
        dataclasses.replace(exp, policies={name: paths[min(k, len(paths) - 1)] for name, paths in seeds.items()},
                            out_dir=os.path.join(exp.out_dir, f"seed_{k + 1}"))
        for k in range(n)
    ]


def _is_number(value) -> bool:
    return isinstance(value, (int, float))  # booleans too: a fall flag joins as the share of seeds that fell


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def join_seed_tables(tables: list[list[dict]]) -> list[dict]:
    """Row-by-row mean ± std of the tables of one scenario over seeds.

    A column equal in every seed is kept; a numeric (or boolean) column that differs becomes
    ``<column>`` (the mean over seeds, NaN left out) and ``<column>_seed_std``.

    Raises:
        ValueError: If the tables differ in rows or columns, or a differing column is not numeric.
    """
    if not tables:
        return []
    first = tables[0]
    for k, table in enumerate(tables[1:], start=2):
        if len(table) != len(first) or any(list(a) != list(b) for a, b in zip(table, first)):
            raise ValueError(f"seed {k}'s table has other rows or columns than seed 1's")
    joined = []
    for i, row in enumerate(first):
        out = {}
        for key, value in row.items():
            values = [table[i][key] for table in tables]
            if all(_same(v, value) for v in values):
                out[key] = value
            elif all(_is_number(v) for v in values):
                mean, std = mean_std(values)
                out[key], out[key + SEED_STD] = round(mean, 4), round(std, 4)
            else:
                raise ValueError(f"column {key!r} of row {i} differs between seeds and is not a number: {values}")
        joined.append(out)
    return joined


def seed_rows(tables: list[list[dict]]) -> list[dict]:
    """Every seed's rows, each with its ``seed`` (1, 2, ...) first: the per-seed values of the CSV."""
    keys: list[str] = []
    for table in tables:
        for row in table:
            keys += [k for k in row if k not in keys]
    return [{"seed": k + 1, **{key: row.get(key, "") for key in keys}} for k, table in enumerate(tables) for row in table]


def seed_mean_std(rows: list[dict], fields) -> dict[str, float]:
    """``<field>_mean`` and ``<field>_std`` over one row per seed, for each of ``fields`` (values read as
    floats). Unlike :func:`join_seed_tables`, a NaN in any seed makes both NaN: a seed that lacks the
    value shows as missing instead of the mean of the others."""
    out = {}
    for field in fields:
        v = np.array([float(r[field]) for r in rows])
        out[f"{field}_mean"], out[f"{field}_std"] = float(np.mean(v)), float(np.std(v))
    return out
