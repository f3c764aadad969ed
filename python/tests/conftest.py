"""Shared fixtures: the command-line tool built from the same tree (the reference the
binding must reproduce bit for bit) and the worked example of the README."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import sys

import pytest

REPO = Path(__file__).resolve().parents[2]

# Test the installed package: run from python/, the source folder crackdamp/ (without the
# compiled module) would otherwise shadow it.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != REPO / "python"]

# The README's worked example: N = 10, mean a = 0.1, seed 20110101, f = 0.6,
# S0 = (-1, 0, -1), S1 = (0, 1, 0), lambda = 1.5.
LOAD = dict(friction=0.6, s0=(-1.0, 0.0, -1.0), s1=(0.0, 1.0, 0.0))
CLI_LOAD = ["--friction", "0.6", "--s0", "-1,0,-1", "--s1", "0,1,0"]


def _cli_path():
    env = os.environ.get("CRACKDAMP_CLI")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "crackdamp"
    if not exe.exists():
        # Build it (a no-op after `cargo test --release`, which builds it for the CLI tests).
        subprocess.run(
            ["cargo", "build", "--release", "--bin", "crackdamp"], cwd=REPO, check=True
        )
    return exe


@pytest.fixture(scope="session")
def cli():
    """Run the CLI: ``cli(*args)`` → CompletedProcess (text, not checked)."""
    exe = _cli_path()
    assert exe.exists(), f"crackdamp CLI not found at {exe}"

    def run(*args, cwd=None):
        return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=cwd)

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Run the CLI with ``--json`` and parse its one JSON object (any exit status ≤ 3)."""

    def run(*args):
        p = cli(*args, "--json")
        assert p.returncode in (0, 3), p.stderr
        return json.loads(p.stdout)

    return run


@pytest.fixture(scope="session")
def worked_csv(cli, tmp_path_factory):
    """The worked example's crack file, written by ``crackdamp generate``."""
    path = tmp_path_factory.mktemp("worked") / "cracks.csv"
    p = cli("generate", "--n", 10, "--mean-a", 0.1, "-o", path)
    assert p.returncode == 0, p.stderr
    return path


@pytest.fixture(scope="session")
def have_cargo():
    return shutil.which("cargo") is not None
