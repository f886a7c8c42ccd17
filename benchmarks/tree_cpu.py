"""Run a command; print its wall time and the CPU time of its whole process tree, as JSON.

Linux only: this process makes itself a child subreaper (``prctl(PR_SET_CHILD_SUBREAPER)``), so
the processes the command leaves running when it exits (the fork server, which outlives the
command's main process by a moment, and the workers forked from it) are reparented here and
reaped, and their CPU time is counted in ``RUSAGE_CHILDREN`` with the command's. On a shared
machine the wall time measures the other load as much as the command; the tree's CPU time is
the work the command did.

Usage: ``python benchmarks/tree_cpu.py COMMAND [ARGS...]`` prints
``{"wall_s": ..., "cpu_s": ..., "returncode": ...}``.
"""

from __future__ import annotations

import ctypes
import json
import os
import resource
import subprocess
import sys
import time

PR_SET_CHILD_SUBREAPER = 36  # <linux/prctl.h>


def measure(command: list[str]) -> dict:
    """Run ``command`` under this script in a new process; its ``{"wall_s", "cpu_s",
    "returncode"}``."""
    done = subprocess.run(
        [sys.executable, __file__, *command], capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout)


def main(argv: list[str]) -> int:
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - start
    while True:  # the orphans of the command are this process's children now
        try:
            os.wait()
        except ChildProcessError:
            break
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = usage.ru_utime + usage.ru_stime
    print(json.dumps({"wall_s": wall, "cpu_s": cpu, "returncode": done.returncode}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
