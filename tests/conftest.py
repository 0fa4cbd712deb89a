"""Shared test fixtures."""

from __future__ import annotations

import sys
from pathlib import Path

# The test helpers (tests/helpers: the finite-element reference, fixtures) live beside the
# tests, not in the package.
sys.path.insert(0, str(Path(__file__).parent))
