"""``python -m detumbler`` runs the command line."""

import sys

from detumbler.cli.main import main

sys.exit(main())
