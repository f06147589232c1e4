"""``python -m lubdyn.bench``: the benchmarks (also ``lubdyn bench``)."""

import sys

from .cli import main

sys.exit(main())
