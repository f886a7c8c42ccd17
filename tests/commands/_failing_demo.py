"""``python _failing_demo.py -m hrisafe demo ARGS``: ``hrisafe demo ARGS`` with a FAIL verdict in a
few seconds, the interpreter ``make demo`` runs in tests/commands/test_demo_target.py.

Its optimize step copies the design folder named by ``$HRISAFE_TEST_DESIGN`` without its runs
(so there is no campaign to run) and edits its design.yaml after the fact: the one assessment
fails a design.yaml that is not the file design.json was made from, so the demo's report says
FAIL and ``hrisafe demo`` exits 1 as it does on any FAIL.
"""

import os
import shutil
import sys

from hrisafe.cli import main
from hrisafe.commands import demo


def _edited_design(out, overwrite) -> int:
    if overwrite and out.exists():
        shutil.move(out, out.with_name(out.name + ".old"))
    source = os.environ["HRISAFE_TEST_DESIGN"]
    shutil.copytree(source, out, ignore=shutil.ignore_patterns("runs"))
    with (out / "design.yaml").open("a") as f:
        f.write("# softened by hand\n")
    return 0


if __name__ == "__main__":
    assert sys.argv[1:3] == ["-m", "hrisafe"], sys.argv
    demo._optimize = _edited_design
    sys.exit(main(sys.argv[3:]))
