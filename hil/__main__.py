"""``python -m hil`` runs the CLI."""

import sys

from hil.cli import console_main

sys.exit(console_main())
