"""Warm simulation workers: importing this module builds the 1 kHz loop's compiled kernel.

The fork server imports it once (it is one of ``hrisafe.processes.SIMULATION_MODULES``), so
every worker forked from the server starts with the loop's CasADi function built and its
library loaded, instead of each building them at its first run (the CasADi expressions, the C
source and its hash: ~0.3 s per process). A spawned worker imports it when it starts, while the
parent goes on. With an empty cache the library is compiled here once, before any worker
could compile it at the same time. Nothing is done when kernels are off or no compiler is
found: the no-compiler warning and any build error are left to the run that needs the kernel.
"""

from __future__ import annotations

import os

from hrisafe import codegen
from hrisafe.systems.kernel_laws import loop_kernel_function


def warm_loop_kernel() -> bool:
    """Build and load the loop kernel unless kernels are off or cannot be built; whether it did."""
    if os.environ.get(codegen.MODE_ENV, "auto") == "off" or codegen.find_compiler() is None:
        return False
    try:
        codegen.compile_kernel(loop_kernel_function())
    except codegen.KernelBuildError:
        return False  # raised again, with its message, by the first station that needs it
    return True


warm_loop_kernel()
