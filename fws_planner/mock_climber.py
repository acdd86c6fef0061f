"""Entry point kept at its old path: runs :mod:`fws_planner.ros.mock_climber`."""

import sys

from fws_planner.ros.mock_climber import main

if __name__ == "__main__":
    sys.exit(main())
