"""ament_python setup for fws_planner (also installable with pip into a plain venv)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "fws_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "benchmarks"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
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
