"""Make ``surfaces`` importable by the fuzz tests and by ``benchmarks/fuzz_all.py``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
