"""What the command-line tools share: arguments of the form ``NAME=VALUE`` or ``NAME=VALUE[,VALUE...]`` that
name a run, or a group of runs, checkpoints or files (``hfplp-eval --policy``, ``hfplp-curves --group``, the
experiment scripts)."""

from __future__ import annotations

__all__ = ["parse_named", "parse_named_value"]


def parse_named_value(spec: str, form: str = "NAME=VALUE") -> tuple[str, str]:
    """``"NAME=value"`` -> ``("NAME", "value")``, the value whole (commas included).

    Raises ``ValueError("expected <form>, got '<spec>'")`` when there is no ``=``, no name or no value.
    """
    name, sep, value = spec.partition("=")
    if not sep or not name or not value:
        raise ValueError(f"expected {form}, got {spec!r}")
    return name, value


def parse_named(spec: str, form: str = "NAME=VALUE[,VALUE...]") -> tuple[str, list[str]]:
    """``"NAME=a,b"`` -> ``("NAME", ["a", "b"])``; empty items between commas are dropped.

    Raises the error of :func:`parse_named_value`, also when only commas follow the ``=``.
    """
    name, value = parse_named_value(spec, form)
    items = [v for v in value.split(",") if v]
    if not items:
        raise ValueError(f"expected {form}, got {spec!r}")
    return name, items
