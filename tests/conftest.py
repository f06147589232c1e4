import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", deadline=None, max_examples=30,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=15,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# The tests live in folders that mirror src/lubdyn (see tests/README.md). Some import
# helpers of another test module by name (``from test_cli import tiny_scene``): every
# folder is on the path, so those imports work wherever the modules live. Test file
# names are unique across the folders. ``helpers/`` holds shared helpers that are not
# tests (``from script_loader import load_script``: a repository script as a module).
_TESTS = Path(__file__).resolve().parent
for _folder in sorted(p for p in _TESTS.iterdir() if p.is_dir() and (
        any(p.glob("test_*.py")) or p.name == "helpers")):
    if str(_folder) not in sys.path:
        sys.path.append(str(_folder))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
