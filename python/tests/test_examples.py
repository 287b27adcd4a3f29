"""The example of docs/python.md runs and prints the CLI's number first (the docs quote it)."""

import subprocess
import sys
from pathlib import Path

from conftest import cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "quickstart.py"


def test_quickstart_runs_and_starts_with_the_cli_number():
    out = subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    first = out.stdout.splitlines()[0]
    ref = cli("contact-model", "contact", "--material", "ice", "--phi-s", 0.2, "--v0-cm-s", 600,
              "--json")["a_over_rp"]
    assert first.endswith(f"= {ref!r}"), first
