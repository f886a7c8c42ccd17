"""Fixtures of the thesis-reproduction tests: quick reproductions shared by the test modules."""

import pytest

from hrisafe.thesis.runner import reproduce


@pytest.fixture(scope="session")
def quick_tables_8_9(tmp_path_factory):
    """One quick reproduction of Tables 8 and 9 (12 runs on 2 workers, ~30 s)."""
    out = tmp_path_factory.mktemp("reproduce")
    result = reproduce(out, ["table8", "table9"], workers=2, quick=True)
    assert result.failed_runs == 0
    return result


@pytest.fixture(scope="session")
def quick_all(tmp_path_factory):
    """The whole quick reproduction (29 runs on 2 workers, ~25 s; for slow tests)."""
    return reproduce(tmp_path_factory.mktemp("reproduce_all"), workers=2, quick=True)
