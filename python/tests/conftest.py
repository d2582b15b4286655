"""Shared fixtures: the repository root and the `gaitlab` command built without symbolica
(`cargo build --release --no-default-features`), whose output the Python API must match."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _find_cli() -> Path | None:
    if os.environ.get("GAITLAB_BIN"):
        return Path(os.environ["GAITLAB_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in (target / "release" / "gaitlab", ROOT / "target" / "release" / "gaitlab"):
        if p.exists():
            return p
    w = shutil.which("gaitlab")
    return Path(w) if w else None


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    """The gaitlab command. Missing: skipped, unless GAITLAB_REQUIRE_CLI=1 (python/ci.sh)."""
    p = _find_cli()
    if p is None or not p.exists():
        msg = "no gaitlab binary: run `cargo build --release --no-default-features` or set GAITLAB_BIN"
        if os.environ.get("GAITLAB_REQUIRE_CLI") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return p


def run_cli(cli: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Runs the gaitlab command in the repository root (so spec paths resolve)."""
    r = subprocess.run(
        [str(cli), *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    if check and r.returncode != 0:
        raise AssertionError(f"gaitlab {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r
