"""`python -m terra`: the `terra` command line."""

import sys

from game.cli import main

sys.exit(main())
