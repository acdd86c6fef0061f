"""The public namespace: lean to import, documented, and what it says it is."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

import fws_planner

HEAVY = ("rclpy", "matplotlib", "clarabel", "dask", "distributed", "ompl")


def _loaded_after(code: str) -> set[str]:
    probe = (f"import sys\n{code}\n"
             f"print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r})))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120, check=True)
    return set(out.stdout.split())


def test_import_and_a_build_load_no_heavy_or_ros_module():
    loaded = _loaded_after(
        "import fws_planner as f\n"
        "fw = f.build_force_workspace(f.PlanarClimber(f.ClimberParams.from_name('table2')), 5)\n"
        "f.plan(fw, f.resolve_body(fw, (0.8, 0.55)), f.resolve_body(fw, (0.7, 0.25)))\n"
        "f.body_map(fw, 0.02)")
    assert loaded == set()


def test_the_cli_parser_loads_no_heavy_module():
    assert _loaded_after("from fws_planner.cli.parser import build_parser; build_parser()") \
        == set()


PUBLIC = [getattr(fws_planner, n) for n in fws_planner.__all__ if n != "__version__"]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_every_public_name_has_a_numpydoc_docstring_with_an_example(obj):
    doc = inspect.getdoc(obj) or ""
    assert "Example" in doc, f"{obj.__name__}: no Examples section"
    if inspect.isfunction(obj):
        for section in ("Parameters", "Returns"):
            assert section in doc, f"{obj.__name__}: no {section} section"
        sig = inspect.signature(obj)
        missing = [p for p, v in sig.parameters.items() if v.annotation is inspect.Parameter.empty]
        assert not missing and sig.return_annotation is not inspect.Parameter.empty, \
            f"{obj.__name__}: unannotated {missing or 'return'}"


def test_label_is_an_int_enum_matching_the_stored_codes():
    from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED

    assert (fws_planner.Label.INFEASIBLE, fws_planner.Label.FEASIBLE,
            fws_planner.Label.MIXED) == (INFEASIBLE, FEASIBLE, MIXED) == (0, 1, 2)


def test_results_have_short_reprs():
    f = fws_planner
    fw = f.build_force_workspace(f.PlanarClimber(f.ClimberParams.from_name("table2")), 6)
    path = f.plan(fw, f.resolve_body(fw, (0.8, 0.55)), f.resolve_body(fw, (0.7, 0.25)),
                  weight="margin")
    for obj in (fw, path, path.waypoints[0], f.body_map(fw, 0.01)):
        assert len(repr(obj)) < 200, repr(obj)[:300]


def test_version_is_the_package_xml_one():
    import re
    from pathlib import Path

    xml = (Path(__file__).resolve().parents[2] / "package.xml").read_text()
    assert fws_planner.__version__ == re.search(r"<version>([^<]+)</version>", xml).group(1)
