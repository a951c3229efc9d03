"""Loading a task: dataclass defaults, TOML task files on top, ``key=value`` overrides last.

A task file (``configs/<task>.toml``) may name a parent with ``extends = "<task>"``; a table (such as
``env.rewards.weights``) extends the default table key by key. Every key is checked against the
schema, so a typo fails with the key's full name and the keys that would have been valid.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import tomllib
import types
import typing
from importlib import resources
from typing import Any

from hfplp_newton.config.schema import ConfigError, TaskCfg


# ----------------------------------------------------------------------------------------------
# dict <-> dataclass


def _type_ok(value: Any, tp: Any) -> bool:
    origin = typing.get_origin(tp)
    if tp is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(_type_ok(value, arg) for arg in typing.get_args(tp))
    if tp is type(None):
        return value is None
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if origin is list:
        (arg,) = typing.get_args(tp)
        return isinstance(value, list) and all(_type_ok(v, arg) for v in value)
    if origin is dict:
        key_tp, val_tp = typing.get_args(tp)
        return isinstance(value, dict) and all(_type_ok(v, val_tp) for v in value.values())
    return isinstance(value, tp)


def _coerce(value: Any, tp: Any) -> Any:
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if typing.get_origin(tp) is list and isinstance(value, list):
        (arg,) = typing.get_args(tp)
        return [_coerce(v, arg) for v in value]
    if typing.get_origin(tp) is dict and isinstance(value, dict):
        _, val_tp = typing.get_args(tp)
        return {k: _coerce(v, val_tp) for k, v in value.items()}
    return value


def _unknown_key(prefix: str, key: str, valid: list[str]) -> ConfigError:
    name = f"{prefix}{key}"
    close = difflib.get_close_matches(key, valid, n=1)
    hint = f" Did you mean '{prefix}{close[0]}'?" if close else ""
    return ConfigError(f"unknown config key '{name}'.{hint} Valid keys here: {', '.join(sorted(valid))}")


def _merge(obj: Any, data: dict[str, Any], prefix: str) -> None:
    hints = typing.get_type_hints(type(obj))
    names = [f.name for f in dataclasses.fields(obj)]
    for key, value in data.items():
        if key not in names:
            raise _unknown_key(prefix, key, names)
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"config key '{prefix}{key}' is a section; got the value {value!r}")
            _merge(current, value, f"{prefix}{key}.")
            continue
        tp = hints[key]
        if isinstance(current, dict) and isinstance(value, dict):
            value = deep_update(current, value)  # a table extends the default table key by key, at every depth
        if not _type_ok(value, tp):
            raise ConfigError(f"config key '{prefix}{key}' expects {_type_name(tp)}, got {value!r}")
        setattr(obj, key, _coerce(value, tp))


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def config_from_dict(data: dict[str, Any]) -> TaskCfg:
    """Build a :class:`TaskCfg` from nested dicts, rejecting unknown keys and wrong types."""
    cfg = TaskCfg()
    _merge(cfg, data, "")
    return cfg


def config_to_dict(cfg: Any) -> dict[str, Any]:
    return dataclasses.asdict(cfg)


# ----------------------------------------------------------------------------------------------
# task files and overrides


def _configs_dir() -> str:
    return str(resources.files("hfplp_newton.configs"))


def available_tasks() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(_configs_dir()) if f.endswith(".toml"))


def _read_task_file(task: str, seen: tuple[str, ...] = ()) -> dict[str, Any]:
    if os.path.sep in task or task.endswith(".toml"):
        path = task
    else:
        path = os.path.join(_configs_dir(), f"{task}.toml")
    if not os.path.isfile(path):
        raise ConfigError(f"unknown task '{task}'. Available tasks: {', '.join(available_tasks())}")
    if path in seen:
        raise ConfigError(f"task '{task}' extends itself through {' -> '.join(seen)}")
    with open(path, "rb") as f:
        try:
            data = tomllib.load(f)
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"cannot parse {path}: {err}") from err
    parent = data.pop("extends", None)
    if parent is None:
        return data
    return deep_update(_read_task_file(parent, (*seen, path)), data, replace_switched_class=True)


def deep_update(base: dict[str, Any], update: dict[str, Any], replace_switched_class: bool = False) -> dict[str, Any]:
    """``base`` with ``update`` merged in, table by table at every depth.

    With ``replace_switched_class`` (a task file over the one it extends), a table naming another
    ``class_name`` replaces its parent's instead: DreamWaQ's estimator arguments mean nothing to DAAC's actor.
    """
    out = dict(base)
    for key, value in update.items():
        current = out.get(key)
        if isinstance(value, dict) and isinstance(current, dict):
            classes = (value.get("class_name"), current.get("class_name"))
            switched = replace_switched_class and None not in classes and classes[0] != classes[1]
            out[key] = value if switched else deep_update(current, value, replace_switched_class)
        else:
            out[key] = value
    return out


def parse_override(text: str) -> dict[str, Any]:
    """``"env.sim.dt=0.002"`` -> ``{"env": {"sim": {"dt": 0.002}}}``; the value is read as TOML."""
    if "=" not in text:
        raise ConfigError(f"override {text!r} is not of the form key.path=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"override {text!r} has an empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as heightfield is a string
    out: dict[str, Any] = {}
    node = out
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value
    return out


def load_task(task: str, overrides: list[str] | None = None) -> TaskCfg:
    """Resolve a task name (or TOML path) and ``key=value`` overrides into a :class:`TaskCfg`."""
    data = _read_task_file(task)
    data.setdefault("name", os.path.splitext(os.path.basename(task))[0])
    for text in overrides or []:
        data = deep_update(data, parse_override(text))
    return config_from_dict(data)
