"""Entry point kept at its old path: runs :mod:`fws_planner.ros.node`."""

import sys

from fws_planner.ros.node import main

if __name__ == "__main__":
    sys.exit(main())
