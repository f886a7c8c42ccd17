"""Fixtures of the report tests: the design folder of a real ``hrisafe optimize`` run.

It comes from the session fixture ``optimize_folder`` (``tests/conftest.py``): the thesis's
request at 0.1 m/s, designed, certified and confirmed in Drake (``move_to_position``,
``clamping``, ``collision``), so the report is tested on what optimize really writes.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def design_dir(optimize_folder):
    """The design folder of the shared optimize run (module docstring)."""
    return optimize_folder
