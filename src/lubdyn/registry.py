"""Registries of components: one type, three feeders.

Each extension point has one :class:`Registry`, defined here:
``interaction_registry``, ``integrator_registry``,
``neighbour_registry`` and ``observable_registry`` (all four in
``REGISTRIES``; ``lubdyn.interactions``, ``lubdyn.integrators``,
``lubdyn.neighbours`` and ``lubdyn.observables`` are the same objects under their
older names). Each is fed by

1. explicit registration of the built-ins (``lubdyn.builtins``),
2. the :meth:`Registry.register` decorator, for classes defined in a notebook, and
3. lazy discovery of entry points in the group ``lubdyn.<kind>``, loaded on first use.

A broken plugin (import error, wrong type, duplicate name) becomes a warning that
names its distribution; the rest of the registry keeps working.
"""

from __future__ import annotations

import difflib
import warnings
from importlib.metadata import entry_points

import attrs

from .errors import RegistryError
from .integrators.base import Integrator
from .interactions.base import Interaction
from .neighbours.base import NeighbourFinder
from .observables.base import Observable


class PluginWarning(UserWarning):
    """A plugin could not be loaded; lubdyn goes on without it.

    Examples
    --------
    Turn broken plugins into errors, e.g. in a plugin's own test suite:

    >>> import warnings
    >>> from lubdyn.registry import PluginWarning
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", PluginWarning)
    ...     import lubdyn
    ...     names = lubdyn.interactions.names()
    """


@attrs.frozen
class Entry:
    """One registered component.

    Attributes
    ----------
    name : the scene name (``type = ...``)
    cls : the component class
    origin : ``"built-in"``, ``"user"`` or the name of the plugin's distribution

    Examples
    --------
    >>> import lubdyn
    >>> e = lubdyn.integrators.entries()[0]
    >>> e.origin
    'built-in'
    """

    name: str
    cls: type
    origin: str  # "built-in", "user" or the distribution name


class Registry:
    """Name -> class mapping for one extension point.

    Parameters
    ----------
    kind : plural name, also the entry-point group suffix (``"interactions"``)
    base : every registered class must subclass this

    Registries hold classes only; the classes themselves carry the physics and
    the units (see each component's docstring).

    Examples
    --------
    >>> import lubdyn
    >>> lubdyn.integrators.get("velocity_verlet").__name__
    'VelocityVerlet'
    >>> "lubrication" in lubdyn.interactions
    True
    """

    def __init__(self, kind: str, base: type, module: str | None = None):
        self.kind = kind
        self._module = module
        self.base = base
        self.group = f"lubdyn.{kind}"
        self._entries: dict[str, Entry] = {}
        self._discovered = False

    # -- feeding ---------------------------------------------------------------
    def add(self, name: str, cls: type, origin: str = "user", replace: bool = False) -> type:
        """Register ``cls`` under ``name`` and return it (sets ``cls.registered_name``).

        Parameters
        ----------
        name : scene name of the component
        cls : a subclass of the registry's ``base``
        origin : who registered it (``"user"``, ``"built-in"`` or a distribution)
        replace : allow replacing another class registered under ``name``

        Raises
        ------
        TypeError
            ``cls`` is not a subclass of the registry's base class.
        RegistryError
            The name is taken by another class and ``replace`` is False.

        Examples
        --------
        >>> import lubdyn
        >>> from lubdyn.observables import Observable
        >>> class Count(Observable):
        ...     def columns(self):
        ...         return ["n"]
        ...     def sample(self, ctx, row):
        ...         return {"n": ctx.state.n}
        >>> lubdyn.observables.add("count_example", Count).registered_name
        'count_example'
        >>> lubdyn.observables.unregister("count_example")
        """
        if not isinstance(cls, type) or not issubclass(cls, self.base):
            raise TypeError(f"{self.kind} entry {name!r} must be a subclass of "
                            f"{self.base.__name__}, got {cls!r}")
        if not replace and name in self._entries and self._entries[name].cls is not cls:
            raise RegistryError(f"{self.kind}: the name {name!r} is already registered "
                                f"(by {self._entries[name].origin}); pick another name or "
                                "pass replace=True")
        self._entries[name] = Entry(name, cls, origin)
        try:
            cls.registered_name = name
        except (AttributeError, TypeError):
            pass
        return cls

    def register(self, name: str | None = None, *, replace: bool = False, origin: str = "user"):
        """Class decorator: ``@lubdyn.interactions.register("my_law")``."""

        def deco(cls):
            attr = getattr(cls, "__dict__", {}).get("name")
            default = attr if isinstance(attr, str) else getattr(cls, "__name__", repr(cls))
            return self.add(name or default, cls, origin=origin, replace=replace)

        return deco

    def unregister(self, name: str) -> None:
        """Remove ``name`` (no error if it is not registered)."""
        self._entries.pop(name, None)

    def _discover(self) -> None:
        if self._discovered:
            return
        self._discovered = True
        for ep in entry_points(group=self.group):
            dist = getattr(ep.dist, "name", None) or "unknown distribution"
            try:
                obj = ep.load()
            except Exception as exc:  # any failure in third-party code
                warnings.warn(f"lubdyn plugin {ep.name!r} from distribution {dist!r} "
                              f"(group {self.group}) failed to import: {exc!r}; skipped.",
                              PluginWarning, stacklevel=2)
                continue
            try:
                self.add(ep.name, obj, origin=dist)
            except (TypeError, RegistryError) as exc:
                warnings.warn(f"lubdyn plugin {ep.name!r} from distribution {dist!r} "
                              f"(group {self.group}) was rejected: {exc}; skipped.",
                              PluginWarning, stacklevel=2)

    # -- reading ---------------------------------------------------------------
    def get(self, name: str) -> type:
        """The class registered under ``name`` (plugins are discovered first).

        Raises
        ------
        RegistryError
            Unknown name; the message suggests close matches.

        Examples
        --------
        >>> import lubdyn
        >>> lubdyn.neighbours.get("cell_list").__name__
        'CellList'
        """
        self._discover()
        try:
            return self._entries[name].cls
        except KeyError:
            close = difflib.get_close_matches(name, list(self._entries), n=3, cutoff=0.5)
            hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
            raise RegistryError(f"unknown {self.kind[:-1]} {name!r}.{hint} Registered: "
                                f"{', '.join(sorted(self._entries)) or 'none'}.") from None

    def entries(self) -> list[Entry]:
        """Every :class:`Entry`, sorted by name (plugins are discovered first).

        Examples
        --------
        >>> import lubdyn
        >>> [e.name for e in lubdyn.neighbours.entries()]
        ['brute_force', 'cell_list']
        """
        self._discover()
        return [self._entries[k] for k in sorted(self._entries)]

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return [e.name for e in self.entries()]

    def __contains__(self, name: str) -> bool:
        self._discover()
        return name in self._entries

    def __getattr__(self, item: str):
        # ``lubdyn.interactions`` is this registry; let it also give the names of the
        # subpackage it registers (``lubdyn.interactions.Interaction``).
        module = self.__dict__.get("_module")
        if module is None or item.startswith("__"):
            raise AttributeError(item)
        import importlib

        try:
            return getattr(importlib.import_module(module), item)
        except AttributeError:
            raise AttributeError(f"{self.kind} registry has no attribute {item!r}") from None

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {len(self._entries)} entries)"


# ---------------------------------------------------------------------------- the registries

#: interactions (scene ``[[interactions]] type``); entry-point group ``lubdyn.interactions``
interaction_registry = Registry("interactions", Interaction, "lubdyn.interactions")
#: integrators (scene ``[integrator] type``); entry-point group ``lubdyn.integrators``
integrator_registry = Registry("integrators", Integrator, "lubdyn.integrators")
#: neighbour finders (scene ``[neighbours] type``); entry-point group ``lubdyn.neighbours``
neighbour_registry = Registry("neighbours", NeighbourFinder, "lubdyn.neighbours")
#: observables (scene ``[[observables]] type``); entry-point group ``lubdyn.observables``
observable_registry = Registry("observables", Observable, "lubdyn.observables")

#: every registry by its kind (the scene section it serves)
REGISTRIES = {"interactions": interaction_registry, "integrators": integrator_registry,
              "neighbours": neighbour_registry, "observables": observable_registry}
