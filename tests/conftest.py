"""Shared fixtures: a headless matplotlib backend and figures closed after every test."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="session", autouse=True)
def _kernel_cache(tmp_path_factory):
    """Compiled loop kernels go to one folder per test session (never the user's cache): a
    session compiles each kernel once, the first time a diagram needs it."""
    from hrisafe.codegen import CACHE_ENV

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENV, str(tmp_path_factory.mktemp("hrisafe-cache")))
        yield
