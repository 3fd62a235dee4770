"""Shared fixtures: the golden outputs of the command line (crates/cli/tests/golden/files), which
the Rust golden test keeps byte-identical to what `trifocal-servo` writes."""

import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
GOLDEN = REPO / "crates" / "cli" / "tests" / "golden" / "files"


@pytest.fixture
def golden():
    """golden("sim-general-motion/summary.json") -> the parsed JSON file the CLI wrote."""

    def load(name):
        path = GOLDEN / name
        assert path.is_file(), f"golden file missing: {path}"
        return json.loads(path.read_text())

    return load
