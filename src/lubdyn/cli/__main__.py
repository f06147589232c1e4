"""``python -m lubdyn.cli`` is the ``lubdyn`` command."""

import sys

from lubdyn.cli import main

sys.exit(main())
