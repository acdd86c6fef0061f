"""``python -m fws_planner`` runs the ``fws`` command line."""

import sys

from fws_planner.cli import main

sys.exit(main())
