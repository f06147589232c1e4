"""Dotted scene keys and the overrides of a sweep variation.

A key names one value of a raw scene dict by its path: ``section.key`` or
``array[index].key``. :func:`apply_override` sets it; :func:`run_id` is the stable
id of a set of overrides (the folder name of its run).

Examples
--------
>>> from lubdyn.sweep.overrides import apply_override, parse_key, run_id
>>> parse_key("interactions[0].cutoff")
['interactions', 0, 'cutoff']
>>> scene = {"particles": {"phi": 0.3}, "interactions": [{"cutoff": 3.0}]}
>>> apply_override(scene, "interactions[0].cutoff", 2.5)
>>> scene["interactions"][0]["cutoff"]
2.5
>>> run_id({"a": 1, "b": 2}) == run_id({"b": 2, "a": 1})
True
"""

from __future__ import annotations

import copy
import hashlib
import json
import re
from collections.abc import Mapping

from ..batch.keys import canonical as _canonical

__all__ = ["parse_key", "apply_override", "run_id", "describe_overrides"]

_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_-]*)((?:\[\s*\d+\s*\])*)$")
_INDEX = re.compile(r"\[\s*(\d+)\s*\]")


# ---------------------------------------------------------------------------- keys


def parse_key(key: str) -> list[str | int]:
    """Split a dotted scene key into its path: ``"interactions[0].cutoff"`` ->
    ``["interactions", 0, "cutoff"]``. Raises ``ValueError`` for a malformed key.

    Examples
    --------
    >>> parse_key("particles.phi")
    ['particles', 'phi']
    >>> parse_key("interactions[1].cutoff")
    ['interactions', 1, 'cutoff']
    """
    if not isinstance(key, str) or not key.strip():
        raise ValueError(f"expected a dotted scene key, got {key!r}")
    path: list[str | int] = []
    for part in key.strip().split("."):
        m = _SEGMENT.match(part.strip())
        if not m:
            raise ValueError(f"cannot read {key!r} as a scene key (use section.key or "
                             f"array[index].key, e.g. 'interactions[0].cutoff')")
        path.append(m.group(1))
        path.extend(int(i) for i in _INDEX.findall(m.group(2)))
    return path


def _show_path(path) -> str:
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


def apply_override(scene: dict, key: str, value) -> None:
    """Set the value at dotted ``key`` in a raw scene dict (in place).

    Missing tables on the way are created; list indices must exist. Raises
    ``ValueError`` with a readable message otherwise. The value is stored as
    written (units are converted when the scene is loaded).

    Examples
    --------
    >>> scene = {"particles": {"phi": 0.3}, "interactions": [{"type": "lubrication"}]}
    >>> apply_override(scene, "particles.phi", 0.4)
    >>> apply_override(scene, "interactions[0].cutoff", 2.5)
    >>> scene["particles"]["phi"], scene["interactions"][0]["cutoff"]
    (0.4, 2.5)
    >>> apply_override(scene, "interactions[3].cutoff", 2.5)
    Traceback (most recent call last):
    ...
    ValueError: interactions[3] does not exist: the base scene has 1 entry in interactions
    """
    path = parse_key(key)
    node = scene
    for k, part in enumerate(path[:-1]):
        nxt = path[k + 1]
        where = _show_path(path[: k + 1])
        if isinstance(part, int):
            if not isinstance(node, list):
                raise ValueError(f"{_show_path(path[:k]) or 'the scene'} is not an array, "
                                 f"so {where} does not exist")
            if part >= len(node):
                raise ValueError(f"{where} does not exist: the base scene has "
                                 f"{len(node)} entr{'y' if len(node) == 1 else 'ies'} in "
                                 f"{_show_path(path[:k])}")
            child = node[part]
        else:
            if not isinstance(node, dict):
                raise ValueError(f"{_show_path(path[:k])} is not a table, so {where} "
                                 "does not exist")
            if part not in node:
                if isinstance(nxt, int):
                    raise ValueError(f"{where} does not exist in the base scene")
                node[part] = {}
            child = node[part]
        if isinstance(nxt, int) and not isinstance(child, list):
            raise ValueError(f"{where} is not an array, so {_show_path(path[: k + 2])} "
                             "does not exist")
        if isinstance(nxt, str) and not isinstance(child, dict):
            raise ValueError(f"{where} is not a table, so {_show_path(path[: k + 2])} "
                             "does not exist")
        node = child
    last = path[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise ValueError(f"{_show_path(path)} does not exist in the base scene")
        node[last] = copy.deepcopy(value)
    else:
        if not isinstance(node, dict):
            raise ValueError(f"{_show_path(path[:-1])} is not a table")
        node[last] = copy.deepcopy(value)


def _flatten(table: Mapping, prefix: str = "") -> dict:
    """Nested tables -> dotted keys (``{"particles": {"phi": x}}`` -> ``particles.phi``)."""
    out: dict = {}
    for key, value in table.items():
        full = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(_flatten(value, full))
        else:
            out[full] = value
    return out


def run_id(overrides: Mapping) -> str:
    """The stable id of a variation: a hash of its overrides (keys sorted, so the
    order in which they are written does not matter); 10 hex digits.

    Examples
    --------
    >>> a = run_id({"particles.phi": 0.4, "particles.seed": 1})
    >>> a == run_id({"particles.seed": 1, "particles.phi": 0.4})
    True
    >>> len(run_id({}))
    10
    """
    text = json.dumps(_canonical(dict(overrides)), sort_keys=True, separators=(",", ":"),
                      allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def describe_overrides(overrides: Mapping) -> str:
    """The overrides as one line of text (``"particles.phi = 0.4, ..."``)."""
    if not overrides:
        return "the base scene"
    return ", ".join(f"{k} = {json.dumps(_canonical(v))}" for k, v in overrides.items())
