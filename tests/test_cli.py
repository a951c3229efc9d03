"""The NAME=VALUE[,VALUE...] arguments of the command-line tools: one parser, one error naming the bad argument."""

from __future__ import annotations

import pytest

from hfplp_newton.tools.cli import parse_named, parse_named_value


def test_a_named_list_splits_at_the_first_equals_sign_and_drops_empty_items():
    assert parse_named("HFPLP-DAAC=runs/s1,runs/s2,") == ("HFPLP-DAAC", ["runs/s1", "runs/s2"])
    assert parse_named("two_phase=1000") == ("two_phase", ["1000"])
    assert parse_named("a=x=y") == ("a", ["x=y"])


@pytest.mark.parametrize("spec", ["runs/s1", "=runs/s1", "name=", "name=,"])
def test_a_spec_without_a_name_or_a_value_is_refused_with_its_text(spec):
    with pytest.raises(ValueError, match=rf"expected NAME=RUN\[,RUN\.\.\.\], got {spec!r}"):
        parse_named(spec, "NAME=RUN[,RUN...]")


def test_a_single_value_is_kept_whole_and_a_missing_one_is_refused():
    assert parse_named_value("s1=runs/a,b/model_500.pt") == ("s1", "runs/a,b/model_500.pt")
    for spec in ("runs/s1", "=runs/s1", "name="):
        with pytest.raises(ValueError, match=rf"expected NAME=RUN, got {spec!r}"):
            parse_named_value(spec, "NAME=RUN")
