"""``python -m hrisafe`` runs the command-line interface."""

import sys

from hrisafe.cli import main

sys.exit(main())
