"""Compiled CasADi kernels: results equal CasADi's own evaluation, the cache is keyed on the
content, and without a compiler the loop falls back to its Python systems (one warning)."""

import warnings

import casadi as ca
import numpy as np
import pytest

from hrisafe import codegen
from hrisafe.codegen import CACHE_ENV, KernelBuildError, compile_kernel, kernels_enabled
from hrisafe.errors import ParameterError


def _function(name: str, scale: float) -> ca.Function:
    x = ca.SX.sym("x", 3)
    y = ca.SX.sym("y", 2)
    return ca.Function(name, [x, y], [scale * ca.sin(x) * y[0] + y[1], ca.dot(x, x) * y])


needs_compiler = pytest.mark.needs_compiler


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    return tmp_path / "kernels"


@needs_compiler
def test_compiled_kernel_equals_casadi_evaluation(cache):
    f = _function("kernel_test_eval", 2.0)
    kernel = compile_kernel(f)
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, y = rng.normal(size=3), rng.normal(size=2)
        kernel.inputs[0][:] = x
        kernel.inputs[1][:] = y
        kernel()
        out0, out1 = (np.asarray(o).ravel() for o in f(x, y))
        # The same IEEE operations in the same order (no fast-math, no FMA contraction).
        np.testing.assert_array_equal(kernel.outputs[0], out0)
        np.testing.assert_array_equal(kernel.outputs[1], out1)
        np.testing.assert_allclose(out0, 2.0 * np.sin(x) * y[0] + y[1], rtol=1e-15)


@needs_compiler
def test_cache_is_keyed_on_content(cache):
    first = compile_kernel(_function("kernel_test_cache", 1.0)).path
    same = compile_kernel(_function("kernel_test_cache", 1.0)).path  # a new, equal function
    other = compile_kernel(_function("kernel_test_cache", 3.0)).path
    assert first == same and first.parent == cache
    assert other != first
    assert sorted(p.name for p in cache.iterdir()) == sorted([first.name, other.name])
    mtime = first.stat().st_mtime_ns
    compile_kernel(_function("kernel_test_cache", 1.0))
    assert first.stat().st_mtime_ns == mtime  # found, not rebuilt


def test_no_compiler_falls_back_with_one_warning(monkeypatch):
    monkeypatch.setenv("PATH", "")
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(codegen, "_warned_no_compiler", False)
    assert codegen.find_compiler() is None
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        assert kernels_enabled("auto") is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert kernels_enabled("auto") is False  # warned once only
        assert kernels_enabled("off") is False
    with pytest.raises(KernelBuildError, match="kernels=on needs a C compiler"):
        kernels_enabled("on")
    with pytest.raises(KernelBuildError, match="no C compiler"):
        compile_kernel(_function("kernel_test_nocc", 1.0))


def test_mode_is_checked(monkeypatch):
    with pytest.raises(ParameterError, match="kernels must be one of auto, on, off; got 'fast'"):
        kernels_enabled("fast")
    monkeypatch.setenv(codegen.MODE_ENV, "off")
    assert kernels_enabled() is False


@needs_compiler
def test_compiler_failure_is_reported(cache, monkeypatch):
    monkeypatch.setattr(codegen, "generate_source", lambda f: "this is not C;")
    with pytest.raises(KernelBuildError, match="failed on kernel"):
        compile_kernel(_function("kernel_test_broken", 1.0))
    assert not any(cache.glob("*.so"))  # nothing half-written left in the cache
