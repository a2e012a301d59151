"""Shared fixtures: the valvetrack binary under test, and a way to run it."""
import json
import os
import subprocess
from pathlib import Path

import pytest

BIN = os.environ.get("VALVETRACK_BIN") or str(
    Path(__file__).resolve().parents[2] / "target" / "debug" / "valvetrack"
)


def run(*args, check=True):
    """Runs valvetrack with `args`; returns the CompletedProcess (text mode)."""
    proc = subprocess.run([BIN, "--quiet", *map(str, args)], capture_output=True, text=True, encoding="utf-8")
    if check and proc.returncode != 0:
        raise AssertionError(
            f"valvetrack {' '.join(map(str, args))} failed ({proc.returncode}):\n{proc.stderr}"
        )
    return proc


def run_json(*args):
    return json.loads(run(*args, "--json").stdout)


@pytest.fixture(scope="session")
def binary():
    if not Path(BIN).is_file():
        raise AssertionError(f"valvetrack binary not found at {BIN}: run `cargo build` first")
    return BIN


@pytest.fixture(scope="session")
def tav_case(tmp_path_factory, binary):
    """A small adult TEE trileaflet phantom, generated once for the session."""
    out = tmp_path_factory.mktemp("tav")
    run("phantom", "--valve", "tav", "--age", "adult", "--modality", "tee", "--seed", 7,
        "--size", "small", "--out", out)
    return out
