"""Shared fixtures: the activeaero module (PYTHONPATH=build/python) and the activeaero driver
(ACTIVEAERO_CLI), so each test compares the module with the command line on the same config."""
import json
import os
import subprocess

import pytest

import activeaero  # noqa: F401  (fails the whole run early if the module is not on PYTHONPATH)

CLI = os.environ.get("ACTIVEAERO_CLI", "")
SOURCE_DIR = os.environ.get("ACTIVEAERO_SOURCE_DIR", "")


def run_cli(*args, expect=0):
    """Runs the driver; returns the completed process, asserting its exit status."""
    assert CLI, "ACTIVEAERO_CLI must name the activeaero executable"
    proc = subprocess.run([CLI, *args], capture_output=True, text=True, check=False)
    assert proc.returncode == expect, f"activeaero {' '.join(args)} -> {proc.returncode}\n{proc.stderr}"
    return proc


def cli_json(*args):
    return json.loads(run_cli(*args, "--json").stdout)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def source_dir():
    assert SOURCE_DIR, "ACTIVEAERO_SOURCE_DIR must name the source tree"
    return SOURCE_DIR
