"""Shared fixtures: a headless matplotlib backend and figures closed after every test."""

import fcntl
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from hrisafe.commands.demo import THESIS_QUESTION  # noqa: E402

#: Why a test marked ``needs_compiler`` is skipped (``make test-nocc`` runs the suite so).
NO_COMPILER = (
    "needs a C compiler to build the loop kernel (cc, gcc or clang on PATH, or $CC) and none is "
    "found: the Python systems' fallback is what runs"
)


def pytest_configure(config):
    config.addinivalue_line("markers", "needs_compiler: builds a compiled kernel (else skipped)")


def pytest_collection_modifyitems(config, items):
    from hrisafe.codegen import find_compiler

    if find_compiler() is not None:
        return
    skip = pytest.mark.skip(reason=NO_COMPILER)
    for item in items:
        if "needs_compiler" in item.keywords:
            item.add_marker(skip)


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


#: The request of the shared optimize run: the thesis's (35 N, neck front of thesis_table_1,
#: law thesis) at 0.1 m/s, so that the confirmation's Drake runs are short (about 4.5 s
#: simulated each instead of 10.5 s at 0.03 m/s).
OPTIMIZE_ARGS = (*THESIS_QUESTION, "--speed", "0.1")


def _built_once(tmp_path_factory, worker_id: str, name: str, build) -> Path:
    """``root/name``, made by ``build(root)`` the first time any pytest-xdist worker of this
    test run asks (the others wait on a lock and read it; nothing a test may write to). root:
    the run's temporary folder that every worker shares."""
    base = tmp_path_factory.getbasetemp()
    root = base if worker_id == "master" else base.parent
    done = root / f"{name}.done"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            path = build(root / name)
            done.write_text(str(path))
        return Path(done.read_text())


@pytest.fixture(scope="session")
def optimize_folder(tmp_path_factory, worker_id):
    """A design folder written by one real ``hrisafe optimize`` run, confirmed in Drake (one
    for the whole test run; read it, copy it to change it)."""
    from hrisafe.cli import main

    def build(root: Path) -> Path:
        out = root / "design"
        code = main(["optimize", *OPTIMIZE_ARGS, "--json", "--out", str(out)])
        assert code in (0, 1), code  # a verdict either way; the tests read it from design.json
        return out

    return _built_once(tmp_path_factory, worker_id, "optimize", build)


#: An uncertainty set whose only key sits at its nominal value: no corners, so a campaign with
#: ``--samples 1`` is the design's own runs in the nominal world twice (6 runs); its target
#: ``--epsilon 0.995`` is one that a single world without a violation meets, but weaker than
#: the least a PASS accepts, so that a clean campaign is INCONCLUSIVE.
NOMINAL_ONLY = "parameters:\n  human.stiffness_scale: {distribution: fixed, value: 1.0}\n"
#: A fault list of one fault (20 missed control cycles at the contact, which the designs hold):
#: the demo campaign's single faults in 2 runs (its clamping and collision), not the built-in
#: list's 16.
ONE_FAULT = (
    "name: one_fault\nfaults:\n  - name: missed_cycles_20\n    description: 20 cycles missed\n"
    "    set: {faults.missed_cycles: 20}\n    start: contact\n    disables: [stop]\n"
)


@pytest.fixture(scope="session")
def demo_folder(optimize_folder, tmp_path_factory, worker_id):
    """The shared design folder in ``hrisafe demo``'s layout: a copy with the demo's campaign
    step run into ``campaign/`` (on a nominal-only set, so that it is 6 runs, and one single
    fault, 2 runs more); one for the whole test run."""
    import shutil

    from hrisafe.commands import demo

    def build(root: Path) -> Path:
        root.mkdir()
        spec = root / "nominal.yaml"
        spec.write_text(NOMINAL_ONLY)
        faults = root / "one_fault.yaml"
        faults.write_text(ONE_FAULT)
        folder = shutil.copytree(optimize_folder, root / "design")
        extra = ("--uncertainty", str(spec), "--faults", str(faults), "--workers", "1")
        code = demo.campaign(folder, samples=1, extra=(*extra, "--epsilon", "0.995"))
        assert code in (1, 3), code  # never PASS: the target is weaker than 0.01 at 0.99
        return folder

    return _built_once(tmp_path_factory, worker_id, "demo", build)
