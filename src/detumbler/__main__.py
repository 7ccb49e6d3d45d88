"""``python -m detumbler`` runs the command line."""

import sys

from detumbler.cli.main import main

# Guarded: Dask's worker processes start by importing the main module.
if __name__ == "__main__":
    sys.exit(main())
