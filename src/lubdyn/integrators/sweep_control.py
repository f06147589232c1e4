"""Old name of :mod:`lubdyn.integrators.pass_control` (kept for imports).

Examples
--------
>>> from lubdyn.integrators import pass_control, sweep_control
>>> sweep_control.SweepControl is pass_control.PassControl
True
"""

from .pass_control import (  # noqa: F401
    CONTROLS,
    FixedControl,
    MonitoredControl,
    PassControl,
    PublishedControl,
    SweepControl,
    relative_l2,
)
