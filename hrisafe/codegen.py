"""CasADi functions as compiled C kernels: generated, built with the machine's C compiler, cached
by content hash and called through ``ctypes`` with preallocated buffers.

The 1 kHz loop cannot afford Python arithmetic per tick (each numpy or pydrake call costs
microseconds). A CasADi ``Function`` of ``SX`` expressions is generated as plain C
(``casadi.CodeGenerator``), compiled once into a shared library and loaded with ``ctypes``; a
call then costs one foreign call with pointers to buffers made at load time, and allocates
nothing.

Cache: libraries live in ``$HRISAFE_CACHE_DIR`` (default ``~/.cache/hrisafe``) under
``kernels/<name>-<hash>.so``; the hash covers the generated C source, the compiler's version
line and the flags, so a change of any of them builds a new library and a cached one is never
stale. A library is compiled into a temporary file and renamed into place, so concurrent
processes (sweep workers) never load a half-written file.

Modes (:func:`kernels_enabled`): ``on`` requires a compiler, ``off`` never compiles, ``auto`` (the
default, or the ``HRISAFE_KERNELS`` environment variable) compiles when a compiler is found and
otherwise warns once and lets the caller use its pure-Python path.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from hrisafe.errors import HrisafeError, ParameterError

#: Environment variable overriding the cache folder.
CACHE_ENV = "HRISAFE_CACHE_DIR"
#: Environment variable giving the default kernel mode (``auto``, ``on`` or ``off``).
MODE_ENV = "HRISAFE_KERNELS"
MODES = ("auto", "on", "off")
#: Compilers tried in order when ``CC`` is unset.
COMPILERS = ("cc", "gcc", "clang")
#: IEEE arithmetic (no fast-math, no fused multiply-add), so a kernel's results match numpy's to
#: rounding on any machine.
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")

_warned_no_compiler = False


class KernelBuildError(HrisafeError):
    """No C compiler, or the compiler failed on a generated kernel."""


def cache_dir() -> Path:
    """The cache folder: ``$HRISAFE_CACHE_DIR`` or ``~/.cache/hrisafe``."""
    override = os.environ.get(CACHE_ENV)
    return Path(override).expanduser() if override else Path.home() / ".cache" / "hrisafe"


def find_compiler() -> str | None:
    """Path of the C compiler (``$CC``, else the first of :data:`COMPILERS` on PATH), or None."""
    names = (os.environ["CC"],) if os.environ.get("CC") else COMPILERS
    for name in names:
        path = shutil.which(name)
        if path is not None:
            return path
    return None


def kernels_enabled(mode: str | None = None) -> bool:
    """Whether to use compiled kernels for ``mode`` (default ``$HRISAFE_KERNELS`` or ``auto``).

    ``auto`` without a compiler warns once per process and returns False; ``on`` without one
    raises :class:`KernelBuildError`.
    """
    global _warned_no_compiler
    mode = os.environ.get(MODE_ENV, "auto") if mode is None else mode
    if mode not in MODES:
        raise ParameterError(f"kernels must be one of {', '.join(MODES)}; got {mode!r}")
    if mode == "off":
        return False
    if find_compiler() is not None:
        return True
    if mode == "on":
        raise KernelBuildError(
            "kernels=on needs a C compiler (cc, gcc or clang on PATH, or $CC); none found"
        )
    if not _warned_no_compiler:
        warnings.warn(
            "no C compiler found (cc, gcc or clang on PATH, or $CC): the 1 kHz loop runs its "
            "pure-Python systems (same results, slower)",
            RuntimeWarning,
            stacklevel=2,
        )
        _warned_no_compiler = True
    return False


@dataclass(frozen=True)
class KernelSignature:
    """Sizes of a kernel's dense column-vector inputs and outputs (entries)."""

    inputs: tuple[int, ...]
    outputs: tuple[int, ...]


class CompiledKernel:
    """A compiled CasADi function with its own argument, result and work buffers.

    Every input and output is a dense column vector. Write the inputs into :attr:`inputs` (or
    point an argument at another buffer with :meth:`bind_input`), call :meth:`__call__`, read
    :attr:`outputs`. Nothing is allocated per call.

    Attributes:
        path: the shared library.
        signature: sizes of the inputs and outputs.
        inputs, outputs: the preallocated float64 buffers.
    """

    def __init__(self, function: ca.Function, path: Path):
        self.path = path
        self.signature = signature_of(function)
        self._lib = ctypes.CDLL(str(path))
        self._fn = getattr(self._lib, function.name())
        self._fn.restype = ctypes.c_int
        self.inputs = [np.zeros(n) for n in self.signature.inputs]
        self.outputs = [np.zeros(n) for n in self.signature.outputs]
        self._arg = (ctypes.c_void_p * max(1, function.sz_arg()))()
        self._res = (ctypes.c_void_p * max(1, function.sz_res()))()
        self._iw = (ctypes.c_longlong * max(1, function.sz_iw()))()
        self._w = (ctypes.c_double * max(1, function.sz_w()))()
        for i, buf in enumerate(self.inputs):
            self._arg[i] = buf.ctypes.data
        for i, buf in enumerate(self.outputs):
            self._res[i] = buf.ctypes.data
        self._mem = ctypes.c_int(0)

    def bind_input(self, index: int, address: int) -> None:
        """Point input ``index`` at ``address`` (a float64 buffer of the input's size that the
        caller keeps alive) instead of its own buffer."""
        self._arg[index] = address

    def bind_output(self, index: int, address: int) -> None:
        """Point output ``index`` at ``address`` (see :meth:`bind_input`)."""
        self._res[index] = address

    def __call__(self) -> None:
        """Evaluate on the bound buffers."""
        if self._fn(self._arg, self._res, self._iw, self._w, self._mem) != 0:
            raise KernelBuildError(f"kernel {self.path.name} returned an error")


def signature_of(function: ca.Function) -> KernelSignature:
    """The dense vector sizes of ``function``'s inputs and outputs; raises if one is a matrix."""
    shapes = [function.size_in(i) for i in range(function.n_in())]
    shapes += [function.size_out(i) for i in range(function.n_out())]
    for shape in shapes:
        if shape[1] != 1:
            raise ParameterError(f"kernel arguments must be column vectors; got shape {shape}")
    return KernelSignature(
        tuple(function.numel_in(i) for i in range(function.n_in())),
        tuple(function.numel_out(i) for i in range(function.n_out())),
    )


def generate_source(function: ca.Function) -> str:
    """The C source CasADi generates for ``function`` (dense arguments)."""
    with tempfile.TemporaryDirectory() as tmp:
        name = f"{function.name()}.c"
        gen = ca.CodeGenerator(name, {"casadi_real": "double", "casadi_int": "long long int"})
        gen.add(function)
        gen.generate(tmp + os.sep)
        return (Path(tmp) / name).read_text()


def compile_kernel(function: ca.Function) -> CompiledKernel:
    """``function`` compiled (or found in the cache) and loaded, with its own buffers.

    The library's path is remembered per (function, compiler, cache folder) for the process,
    so building many diagrams generates and hashes the source once. Raises KernelBuildError.
    """
    compiler = find_compiler()
    if compiler is None:
        raise KernelBuildError("no C compiler found (cc, gcc or clang on PATH, or $CC)")
    folder = cache_dir() / "kernels"
    key = (id(function), compiler, str(folder))
    known = _libraries.get(key)
    if known is None or known[0] is not function or not known[1].exists():
        source = generate_source(function)
        version = _compiler_version(compiler)
        digest = hashlib.sha256("\n".join([source, version, *CFLAGS]).encode()).hexdigest()[:16]
        path = folder / f"{function.name()}-{digest}.so"
        if not path.exists():
            folder.mkdir(parents=True, exist_ok=True)
            _build(compiler, source, path)
        known = _libraries[key] = (function, path)
    return CompiledKernel(function, known[1])


# (id(function), compiler, folder) -> (function, library); the function is kept so its id
# cannot be reused by another object.
_libraries: dict[tuple[int, str, str], tuple[ca.Function, Path]] = {}


def _compiler_version(compiler: str) -> str:
    result = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False)
    return result.stdout.splitlines()[0] if result.stdout else compiler


def _build(compiler: str, source: str, path: Path) -> None:
    """Compile ``source`` into ``path`` through a temporary sibling (atomic rename)."""
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        c_file = Path(tmp) / "kernel.c"
        c_file.write_text(source)
        so_file = Path(tmp) / path.name
        result = subprocess.run(
            [compiler, *CFLAGS, str(c_file), "-o", str(so_file), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            raise KernelBuildError(
                f"{compiler} failed on kernel {path.name}: {result.stderr.strip()[:500]}"
            )
        os.replace(so_file, path)
