"""examples/ works as its README says: the three API scripts run, and the plug-in package
installs (into a temporary folder, as pip would into a venv), runs from a scenario by its
kinds, and passes its own test."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "examples"
PACKAGE = EXAMPLES / "plugin_package"
SCRIPT = __import__("pathlib").Path(sys.executable).parent / "collision-course"
CLI = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "collision_course.cli.main"]


def run(cmd, cwd, site=None, timeout=240):
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    if site:
        env["PYTHONPATH"] = str(site)
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("script,args,expect", [
    ("run_scenario.py", [], "thesis_two_robots: 0 contacts"),
    ("measure_loop.py", [ROOT / "scenarios" / "gen_crossing.yaml", "1"], "cpa  horizon 3 s: recall"),
    ("custom_listener.py", [ROOT / "scenarios" / "head_on.yaml"], "a - b: closest surface gap"),
])
def test_api_scripts_run(tmp_path, script, args, expect):
    done = run([sys.executable, EXAMPLES / script, *args], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert expect in done.stdout and "Traceback" not in done.stderr


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    done = run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                "--disable-pip-version-check", "--target", site, PACKAGE], cwd=site)
    assert done.returncode == 0, done.stderr
    return site


def test_plugin_package_runs_by_kind_from_the_cli(site, tmp_path):
    scenario = PACKAGE / "scenarios" / "crossing_tau.yaml"
    ok = run([*CLI, "validate", scenario], cwd=tmp_path, site=site)
    assert ok.returncode == 0, ok.stderr
    done = run([*CLI, "run", scenario, "--out", "out"], cwd=tmp_path, site=site)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert (metrics["predictor"], metrics["avoidance"], metrics["contacts"]) == ("tau", "yield_by_rank", 0)
    without = run([*CLI, "validate", scenario], cwd=tmp_path)          # not installed: unknown kind
    assert without.returncode == 2 and "unknown predictor 'tau'" in without.stderr


def test_plugin_package_passes_its_own_test(site, tmp_path):
    done = run([sys.executable, "-m", "pytest", "-q", "-o", "addopts=", "-p", "no:cacheprovider", PACKAGE / "tests"],
               cwd=tmp_path, site=site)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "3 passed" in done.stdout
