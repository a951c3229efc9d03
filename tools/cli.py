"""What the command-line tools share: arguments of the form ``NAME=VALUE[,VALUE...]`` that name a group
of runs, checkpoints or files (``hfplp-eval --policy``, ``hfplp-curves --group``, the experiment scripts)."""

from __future__ import annotations

__all__ = ["parse_named"]


def parse_named(spec: str, form: str = "NAME=VALUE[,VALUE...]") -> tuple[str, list[str]]:
    """``"NAME=a,b"`` -> ``("NAME", ["a", "b"])``; empty items between commas are dropped.

    Raises ``ValueError("expected <form>, got '<spec>'")`` when there is no ``=``, no name or no value.
    """
    name, sep, values = spec.partition("=")
    items = [v for v in values.split(",") if v]
    if not sep or not name or not items:
        raise ValueError(f"expected {form}, got {spec!r}")
    return name, items
