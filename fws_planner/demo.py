"""Entry point kept at its old path: runs :mod:`fws_planner.ros.demo`."""

import sys

from fws_planner.ros.demo import main

if __name__ == "__main__":
    sys.exit(main())
