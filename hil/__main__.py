"""``python -m hil`` runs the CLI."""

import sys

from hil.cli import main

sys.exit(main())
