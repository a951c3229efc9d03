"""Files: an atomic write leaves no temporary beside its file, and the CSV reader names every bad file."""

from __future__ import annotations

import os

import pytest

from hfplp_newton.io import atomic_open, atomic_write_text, read_csv_rows


def test_a_failed_atomic_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "table.csv"
    atomic_write_text(path, "a,b\n1,2\n")
    with pytest.raises(RuntimeError), atomic_open(path) as f:
        f.write("a,b\n")
        raise RuntimeError("crash mid-write")
    assert path.read_text() == "a,b\n1,2\n"
    assert os.listdir(tmp_path) == ["table.csv"]


def test_csv_rows_come_back_as_strings_keyed_by_the_header(tmp_path):
    path = tmp_path / "report.csv"
    atomic_write_text(path, "leg,rms\nFL,0.25\nall,\n")
    assert read_csv_rows(path, ("leg", "rms")) == [{"leg": "FL", "rms": "0.25"}, {"leg": "all", "rms": ""}]


def test_csv_reader_names_a_missing_file_an_empty_table_and_a_missing_column(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no file .*walk_test\.csv \(run the checks first\)"):
        read_csv_rows(tmp_path / "walk_test.csv", hint="run the checks first")
    header_only = tmp_path / "empty.csv"
    atomic_write_text(header_only, "leg,rms\n")
    with pytest.raises(ValueError, match="empty.csv has no rows"):
        read_csv_rows(header_only)
    table = tmp_path / "old.csv"
    atomic_write_text(table, "leg,rms\nFL,0.3\n")
    with pytest.raises(ValueError, match=r"old.csv lacks the columns \['joint'\]"):
        read_csv_rows(table, ("leg", "joint"))
