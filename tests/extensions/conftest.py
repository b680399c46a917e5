"""Puts tests/stabilizer/ on sys.path, so the extension tests import ``admittance_helpers`` by
name as the stabilizer tests do (tests/stabilizer/ has no ``__init__.py``).
"""

import sys
from pathlib import Path

_STABILIZER_TESTS = str(Path(__file__).resolve().parents[1] / "stabilizer")
if _STABILIZER_TESTS not in sys.path:
    sys.path.insert(0, _STABILIZER_TESTS)
