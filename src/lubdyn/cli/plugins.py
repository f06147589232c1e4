"""``lubdyn plugins``: every component a scene can name, with its class and origin."""

from __future__ import annotations

from ..errors import EXIT_OK
from .commands import register_command


def _cmd_plugins(args) -> int:
    from ..registry import REGISTRIES

    rows = []
    for group, reg in REGISTRIES.items():
        for e in reg.entries():
            rows.append((group, e.name, f"{e.cls.__module__}.{e.cls.__qualname__}", e.origin))
    widths = [max(len(r[k]) for r in rows + [("group", "name", "class", "origin")])
              for k in range(4)]
    current = None
    for group, name, path, origin in rows:
        if group != current:
            if current is not None:
                print()
            print(f"{group}:")
            current = group
        print(f"  {name:<{widths[1]}}  {path:<{widths[2]}}  {origin}")
    return EXIT_OK


PLUGINS_EPILOG = """\
Components come from lubdyn itself ("built-in"), from classes registered in your
own code ("user"), or from installed distributions declaring entry points in the
groups lubdyn.interactions, lubdyn.integrators, lubdyn.neighbours and
lubdyn.observables (the origin column names the distribution). The names are
what a scene's  type = "..."  refers to.
"""


register_command("plugins", "list the registered interactions, integrators, neighbour "
                 "finders and observables", lambda p: None, _cmd_plugins,
                 description="List every component a scene can name, with its class and "
                             "where it comes from.", epilog=PLUGINS_EPILOG)
