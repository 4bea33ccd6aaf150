"""Shared fixtures: the CLI binary the package is compared with (built by `cargo build --release`)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the floatsim CLI of this checkout; fails (never skips) when it is not built."""
    exe = pathlib.Path(os.environ.get("FLOATSIM_BIN", ROOT / "target" / "release" / "floatsim"))
    assert exe.is_file(), f"{exe} is not built: run `cargo build --release` first (./test.sh does)"

    def run(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check:
            assert p.returncode == 0, p.stderr
        return p

    return run
