"""Files: atomic writes (a crash leaves either the old file or the new one, never half of one) and the
one reader of the CSV tables the tools write."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from typing import IO, Any

__all__ = ["atomic_open", "atomic_write_json", "atomic_write_text", "atomic_torch_save", "read_csv_rows"]


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success it replaces ``path`` in one rename."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, mode) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_open(path, "w") as f:
        f.write(text)


def atomic_write_json(path: str | os.PathLike, data: Any) -> None:
    with atomic_open(path, "w") as f:
        json.dump(data, f, indent=2, sort_keys=False)
        f.write("\n")


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> None:
    import torch

    with atomic_open(path, "wb") as f:
        torch.save(obj, f)


def read_csv_rows(path: str | os.PathLike, columns: Iterable[str] = (), hint: str = "") -> list[dict[str, str]]:
    """The rows of the CSV table at ``path`` as dicts of strings, header names as keys.

    One clear error per bad file: :class:`FileNotFoundError` when there is no file, :class:`ValueError` when
    it has no rows or lacks one of ``columns``. ``hint`` (e.g. the command that writes the file) closes
    each message.
    """
    path = os.fspath(path)
    tail = f" ({hint})" if hint else ""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no file {path}{tail}")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path} has no rows{tail}")
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        raise ValueError(f"{path} lacks the columns {missing}{tail}")
    return rows
