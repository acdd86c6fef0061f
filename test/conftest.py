"""Session-wide test environment: headless figures, DDS on loopback, a private domain.

Every test session gets its own ROS_DOMAIN_ID (so parallel sessions never meet) and the
project's own Fast DDS profile (config/fastdds_loopback.xml), which binds every socket to
127.0.0.1. Subprocesses started by the tests inherit both through os.environ.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

os.environ["MPLBACKEND"] = "Agg"
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "config" / "fastdds_loopback.xml")
# not ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: rmw_fastrtps would replace the profile's
# transports (sockets on 0.0.0.0 and every interface, shared memory besides)
os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
if "FWS_TEST_DOMAIN_ID" not in os.environ:
    # 1..100 keeps clear of 0 (the default a user's robot network is likely on)
    os.environ["FWS_TEST_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 100))
os.environ["ROS_DOMAIN_ID"] = os.environ["FWS_TEST_DOMAIN_ID"]
