"""``python -m ehbfta``: the command line."""

import sys

from ehbfta.cli import main

sys.exit(main())
