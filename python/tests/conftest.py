"""What the module's tests share: the source tree, the td3sim command line and its JSON."""

import json
import os
import pathlib
import subprocess

import pytest

import td3sim

SOURCE = pathlib.Path(__file__).resolve().parents[2]
BINARY = td3sim._native.binary_path()


def cli(*args, check=True):
    """`td3sim ARGS` (log level error), its stdout; exit code 0 expected with check."""
    done = subprocess.run([BINARY, "--log-level", "error", *args], capture_output=True, text=True,
                          cwd=SOURCE)
    if check and done.returncode != 0:
        raise AssertionError(f"td3sim {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done


def cli_json(*args):
    return json.loads(cli(*args).stdout)


@pytest.fixture(autouse=True)
def in_source_tree(monkeypatch):
    """Every test runs in the source tree, as the docs' commands do."""
    monkeypatch.chdir(SOURCE)
