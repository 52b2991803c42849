"""Shared fixtures: the repository, and the command line (`cargo xtask`) whose results the
bindings must reproduce."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


def xtask_binary() -> Path:
    """The `xtask` binary of the workspace's release build (`cargo build --release
    --workspace`, as .ci/run does), or $OCTOARM_XTASK."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return Path(os.environ.get("OCTOARM_XTASK", target / "release" / "xtask"))


@pytest.fixture(scope="session")
def xtask():
    """Runs `cargo xtask ARGS...` (the built binary, so no rebuild) and fails on error."""
    binary = xtask_binary()
    if not binary.exists():
        pytest.fail(f"{binary} not found: run `cargo build --release -p xtask` first")

    def run(*args: str) -> None:
        done = subprocess.run(
            [str(binary), *args], cwd=REPO, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr

    return run
