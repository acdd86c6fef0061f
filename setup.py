"""ament_python setup for fws_planner (also installable with pip into a plain venv).

The one version string lives in package.xml; setup() reads it from there, and
``fws_planner.__version__`` reads it back from the installed package's metadata.
"""

import re
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

package_name = "fws_planner"
here = Path(__file__).resolve().parent
version = re.search(r"<version>([^<]+)</version>", (here / "package.xml").read_text()).group(1)

setup(
    name=package_name,
    version=version,
    packages=find_packages(exclude=["test", "test.*", "benchmarks"]),
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
    ],
    python_requires=">=3.10",
    # The library and the CLI. rclpy and the message packages come from a ROS 2 Jazzy
    # install (rosdep, package.xml) or from the pip wheels (extra "ros"); see the README.
    install_requires=[
        "setuptools",
        "numpy>=1.26",
        "scipy>=1.11",
        "networkx>=3.0",
        "shapely>=2.1",
        "PyYAML>=6.0",
        "tqdm>=4.60",
        "matplotlib>=3.7",
    ],
    extras_require={
        "ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"],
        "reference": ["clarabel>=0.9"],
        "scale": ["dask>=2024.1", "distributed>=2024.1"],
        "bench": ["psutil>=5.9", "ompl>=1.6", "clarabel>=0.9"],
    },
    zip_safe=False,
    maintainer="fws_planner developers",
    maintainer_email="fws-planner@example.invalid",
    description="Force-Workspace motion planning for multi-limb robots that push on walls.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "fws = fws_planner.cli:main",
            "fws_planner_node = fws_planner.ros.node:main",
            "fws_mock_climber = fws_planner.ros.mock_climber:main",
        ],
    },
)
