"""Shared fixtures of the Python module's tests (docs/python.md).

ctest runs them with PYTHONPATH=<build>/python (the package lfmcts) and LFMCTS_HIGHWAY, the
highway binary the module's results are compared with; without it those tests are skipped.
"""

import json
import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def highway():
    """Runs the highway binary: highway(args) -> CompletedProcess (text, not checked)."""
    binary = os.environ.get("LFMCTS_HIGHWAY")
    if not binary or not os.path.exists(binary):
        pytest.skip("LFMCTS_HIGHWAY (the highway binary) not given")

    def run(*args):
        return subprocess.run([binary, "--quiet", *args], capture_output=True, text=True)

    return run


@pytest.fixture
def config_file(tmp_path):
    """Writes a configuration dict to a JSON file: config_file(dict) -> path."""

    def write(config, name="config.json"):
        path = tmp_path / name
        path.write_text(json.dumps(config))
        return str(path)

    return write
