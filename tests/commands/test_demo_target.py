"""``make demo``'s exit status is the demo's verdict: 0 on PASS, non-zero on FAIL (after
everything is written, saying where the report is) and on bad input. The target once turned the
demo's exit 1 (FAIL) into success."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HELPER = Path(__file__).with_name("_failing_demo.py")

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs make")


def _make_demo(tmp_path: Path, interpreter: Path, env: dict | None = None):
    """``make demo`` in the project with ``interpreter`` as its Python and a fresh --out."""
    stamp = tmp_path / "installed"
    stamp.touch()  # newer than pyproject.toml: make installs nothing
    out = tmp_path / "demo"
    argv = ["make", "-s", "-C", str(ROOT), "demo", f"PY={interpreter}", f"STAMP={stamp}"]
    argv.append(f"DEMO_OUT={out}")
    done = subprocess.run(argv, capture_output=True, text=True, env={**os.environ, **(env or {})})
    return done, out


def _interpreter(tmp_path: Path, body: str) -> Path:
    script = tmp_path / "python"
    script.write_text(f"#!/bin/sh\n{body}\n")
    script.chmod(0o755)
    return script


@pytest.mark.parametrize("status", [0, 2])
def test_the_target_passes_on_pass_and_fails_on_bad_input(tmp_path, status):
    done, out = _make_demo(tmp_path, _interpreter(tmp_path, f'echo "$@"; exit {status}'))
    assert done.stdout == f"-m hrisafe demo --out {out} --overwrite\n"
    assert (done.returncode == 0) is (status == 0)
    assert "FAIL" not in done.stderr


def test_a_fail_verdict_fails_make_demo_after_writing_everything(optimize_folder, tmp_path):
    python = _interpreter(tmp_path, f'exec {sys.executable} {HELPER} "$@"')
    done, out = _make_demo(tmp_path, python, {"HRISAFE_TEST_DESIGN": str(optimize_folder)})
    assert done.returncode != 0, done.stderr
    assert done.stdout.splitlines()[-1].endswith("; verdict FAIL")
    pdf = out / "report.pdf"
    assert pdf.is_file() and (out / "design.json").is_file()
    assert (
        "hrisafe demo: FAIL, not met: design.yaml is the file design.json was made from"
        in done.stderr
    )
    assert f"make demo: the verdict is FAIL; everything is written, {pdf} says why" in done.stderr
