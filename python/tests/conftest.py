"""Shared fixtures: the CLI binaries of this checkout (the numbers the bindings must match) and
small inputs made with them. `cargo xtask python-test` sets PEBBLE_CONTACT_BIN_DIR (target/debug)
and PEBBLE_CONTACT_SWEEP_DIR (a smoke sweep it ran)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN_DIR = Path(os.environ.get("PEBBLE_CONTACT_BIN_DIR", ROOT / "target" / "debug"))


def cli(name, *args, parse_json=True):
    """Runs a CLI binary of this checkout; its stdout parsed as JSON (or the text)."""
    exe = BIN_DIR / name
    if not exe.exists():
        pytest.fail(f"{exe} is missing: run `cargo xtask python-test` (it builds the CLIs first)")
    out = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    if out.returncode != 0:
        raise AssertionError(f"{name} {' '.join(map(str, args))} failed: {out.stderr}")
    return json.loads(out.stdout) if parse_json else out.stdout


@pytest.fixture(scope="session")
def pebble(tmp_path_factory):
    """A synthetic ice pebble (collision-sim test-pebble, radius 3 r0)."""
    p = tmp_path_factory.mktemp("pebble") / "pebble.json"
    cli("collision-sim", "test-pebble", "--radius-r0", 3, "--keep", 0.5, "--seed", 1,
        "--out", p, parse_json=False)
    return p


@pytest.fixture(scope="session")
def collision_run(tmp_path_factory, pebble):
    """A short collision of two copies of `pebble` (a few thousand steps)."""
    out = tmp_path_factory.mktemp("run") / "run"
    cli("collision-sim", "run", "--pebble", pebble, "--v0-cm-s", 300, "--max-steps", 3000,
        "--no-figure", "--out", out, parse_json=False)
    return out


@pytest.fixture(scope="session")
def sweep_dir():
    """The smoke sweep folder `cargo xtask python-test` ran."""
    d = os.environ.get("PEBBLE_CONTACT_SWEEP_DIR")
    if not d:
        pytest.fail("PEBBLE_CONTACT_SWEEP_DIR is not set: run `cargo xtask python-test`")
    return Path(d)
