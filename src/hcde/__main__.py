"""``python -m hcde`` runs the command line."""

import sys

from hcde.cli import main

sys.exit(main())
