"""One factory of small, valid scenes for tests, examples and plugin authors.

:func:`example_scene` returns a scene *dict* (the structure of a scene TOML file),
ready for :func:`lubdyn.scene.load_scene` and :func:`lubdyn.scene.build_simulation`;
:func:`write_scene` writes one as a TOML file (for ``lubdyn run`` and the other
commands)::

    from lubdyn.scene import build_simulation
    from lubdyn.testing import example_scene

    sim = build_simulation(example_scene("lees_edwards", integrator={"type": "euler",
                                                                    "dt": 1e-5}))
    sim.run(steps=20)

The physics is the paper's suspension in reduced units (radius a = 1, density 1,
lengths in a, times in the reduced time unit of the scene): Ball-Melrose pair
lubrication (viscosity 8.46, cutoff 3 a) and the DLVO-type repulsion
(``f0 = 8.4318e-3``, ``tau = 1000``); with walls also the wall lubrication. The
three kinds:

``"walls"``
    a box between two walls sliding at the shear rate 0.05 (boundary ``walls``);
``"lees_edwards"``
    a box periodic in z with sliding (Lees-Edwards) images, shear rate 0.05;
``"periodic"``
    a box periodic in all directions with no imposed flow (boundary ``none``).

What differs between the scenes of the tests is a keyword each: the box (``n`` and
``phi``, or ``size``), the particles block, the laws (``lubrication``,
``repulsion``, ``wall_lubrication``, ``contact``, ``laws``), the integrator block,
the run length and the output block; any other top-level section is replaced
through ``**overrides``.

:func:`contact_cluster` makes the other set-up the contact tests share: a
:class:`~lubdyn.state.State` of unequal spheres chained in contact.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = ["example_scene", "write_scene", "contact_cluster", "SCENE_KINDS",
           "DEFAULT_INTEGRATOR"]

#: the boundary each kind uses
SCENE_KINDS = {"walls": "walls", "lees_edwards": "lees_edwards", "periodic": "none"}
#: the integrator block used when none is given
DEFAULT_INTEGRATOR = {"type": "semi_implicit", "dt": 1e-3}
_VISCOSITY = 8.46
_SHEAR_RATE = 0.05
_LUBRICATION = {"type": "lubrication", "cutoff": 3.0}
_REPULSION = {"type": "repulsion", "f0": 8.4318e-3, "tau": 1000}
_DEFAULT = object()  # "not given": the default law table or observables list


def _box_size(n: int, phi: float) -> float:
    """Edge [a] of the cube holding ``n`` unit spheres at volume fraction ``phi``."""
    return (n * 4.0 / 3.0 * math.pi / phi) ** (1.0 / 3.0)


def _merged(base: dict, extra: Mapping | None) -> dict:
    """``base`` updated with ``extra``; a key given as None is removed."""
    out = dict(base)
    for key, value in (extra or {}).items():
        if value is None:
            out.pop(key, None)
        else:
            out[key] = value
    return out


def _law(default: dict, given) -> dict | None:
    if given is _DEFAULT:
        return dict(default)
    return None if given is None else _merged(default, given)


def _laws(walls: bool, lubrication, repulsion, wall_lubrication, contact, laws) -> list:
    """The ``interactions`` list: lubrication, repulsion, wall lubrication (with
    walls unless told), the contact law(s), then ``laws``."""
    out = [_law(_LUBRICATION, lubrication), _law(_REPULSION, repulsion)]
    if walls if wall_lubrication is None else wall_lubrication:
        out.append({"type": "wall_lubrication"})
    if contact is not None:
        for table in [contact] if isinstance(contact, Mapping) else contact:
            out.append(dict(table) if "type" in table else {"type": "contact", **table})
    out.extend(dict(t) for t in laws)
    return [t for t in out if t is not None]


def example_scene(kind: str = "walls", n: int | None = None, phi: float = 0.4,
                  seed: int = 3, integrator: dict | None = None,
                  rotation: bool | None = True, *,
                  size: float | Sequence[float] | None = None, steps: int = 50,
                  sample_every: int = 10, shear_rate: float = _SHEAR_RATE,
                  viscosity: float = _VISCOSITY, particles: Mapping | None = None,
                  lubrication: Mapping | None = _DEFAULT, repulsion: Mapping | None = _DEFAULT,
                  wall_lubrication: bool | None = None,
                  contact: Mapping | Sequence[Mapping] | None = None,
                  laws: Sequence[Mapping] = (), output: Mapping | None = _DEFAULT,
                  observables=_DEFAULT, **overrides) -> dict:
    """A small valid scene dict of the given ``kind``.

    Every quantity is in the reduced units of a scene file (lengths in sphere radii
    a, times in the scene's time unit, viscosities in its viscosity unit).

    Parameters
    ----------
    kind : ``"walls"``, ``"lees_edwards"`` or ``"periodic"`` (see the module doc)
    n : number of spheres; sets the cube edge from ``phi``,
        ``L = (n 4/3 pi / phi)^(1/3)`` [a] (default: a 12 a cube, which at
        ``phi = 0.4`` holds 165 spheres)
    phi : solid volume fraction of the random packing [-]
    seed : seed of the random packing
    integrator : the ``[integrator]`` table (default ``DEFAULT_INTEGRATOR``:
        semi-implicit, ``dt = 1e-3``)
    rotation : whether the spheres rotate (None: no ``rotation`` key, the scene
        default)
    size : box edge [a]: a number (``box.size``, a cube) or three edges
        (``box.lengths``); overrides ``n``
    steps : ``[run] steps`` (replace ``run`` through ``overrides`` for a strain)
    sample_every : ``[output] sample_every`` [steps]
    shear_rate : imposed shear rate [1/time] of the ``walls`` and ``lees_edwards``
        kinds (no ``[flow]`` for ``periodic``)
    viscosity : ``[fluid] viscosity`` [viscosity unit]
    particles : further keys of ``[particles]`` (``min_gap``, ``initial_velocity``,
        ``size_distribution``, ...); a key given as None is removed
    lubrication, repulsion : keys changed in the default law table (e.g.
        ``{"regularisation": 1e-3}``, ``{"f0": 0.01, "cutoff": 3.0}``); None leaves
        the law out
    wall_lubrication : whether the wall lubrication is added (default: with walls)
    contact : a contact law table, or a list of them, added after the lubrication
        laws; a table without ``type`` is the frictional pair contact
        (``{"kn": 1e4, "mu": 0.5}`` means ``{"type": "contact", "kn": 1e4, "mu": 0.5}``)
    laws : further interaction tables, added last (e.g. a body force)
    output : further keys of ``[output]`` (``plots``, ``checkpoint_every``, ...);
        a key given as None is removed; ``output=None``: no ``[output]`` (the
        scene defaults, ``sample_every`` too)
    observables : the ``observables`` list (default: diagnostics and stress, or
        momentum without imposed flow; None: no list, the scene default)
    overrides : top-level keys that replace the generated ones (``title``, ``box``,
        ``flow``, ``interactions``, ``neighbours``, ``run``, ...); None removes one

    Returns
    -------
    dict
        A fresh dict (safe to modify).

    Raises
    ------
    ValueError
        For an unknown kind, or both ``n`` and ``size``.

    Examples
    --------
    >>> from lubdyn.scene import load_scene
    >>> d = example_scene("lees_edwards", size=8.0, phi=0.3, rotation=None,
    ...                   lubrication={"regularisation": 1e-3}, repulsion=None,
    ...                   contact={"kn": 1e4, "mu": 0.5}, output={"plots": False},
    ...                   observables=None, title="demo")
    >>> [t["type"] for t in d["interactions"]], d["box"], d["output"]
    (['lubrication', 'contact'], {'size': 8.0, 'boundary': 'lees_edwards'}, \
{'sample_every': 10, 'plots': False})
    >>> load_scene(d).arrays["n"]      # 8 a cube at phi 0.3
    37
    >>> example_scene("walls", size=(9, 9, 9), n=None)["box"]["lengths"]
    [9, 9, 9]
    """
    if kind not in SCENE_KINDS:
        raise ValueError(f"unknown scene kind {kind!r}; use one of {sorted(SCENE_KINDS)}")
    if n is not None and size is not None:
        raise ValueError("give n or size, not both")
    boundary = SCENE_KINDS[kind]
    if size is None:
        size = 12 if n is None else _box_size(int(n), float(phi))
    box = ({"lengths": list(size)} if isinstance(size, Sequence) else {"size": size})
    scene: dict = {"box": {**box, "boundary": boundary}}
    if boundary != "none":
        scene["flow"] = {"shear_rate": shear_rate}
    part = {"phi": phi, "seed": seed}
    if rotation is not None:
        part["rotation"] = rotation
    if observables is _DEFAULT:
        observables = [{"type": "diagnostics"},
                       {"type": "stress"} if boundary != "none" else {"type": "momentum"}]
    scene.update({
        "fluid": {"viscosity": viscosity},
        "particles": _merged(part, particles),
        "interactions": _laws(boundary == "walls", lubrication, repulsion, wall_lubrication,
                              contact, laws),
        "integrator": dict(integrator or DEFAULT_INTEGRATOR),
        "observables": observables,
        "run": {"steps": int(steps)},
        "output": None if output is None else _merged(
            {"sample_every": int(sample_every)}, None if output is _DEFAULT else output),
    })
    for key, value in overrides.items():
        scene[key] = value
    return copy.deepcopy({k: v for k, v in scene.items() if v is not None})


def write_scene(path, scene: Mapping) -> Path:
    """Write the scene dict ``scene`` as a TOML scene file at ``path``; returns the path.

    Examples
    --------
    >>> import tempfile, pathlib, tomllib
    >>> p = write_scene(pathlib.Path(tempfile.mkdtemp()) / "s.toml", example_scene(steps=5))
    >>> tomllib.loads(p.read_text())["run"]
    {'steps': 5}
    """
    import tomli_w

    path = Path(path)
    path.write_text(tomli_w.dumps(dict(scene)))
    return path


def contact_cluster(seed: int = 4, n: int = 12, centre: float = 10.0, box: float = 20.0,
                    delta: float = 1e-2, speed: float = 0.05, rotation: bool = True):
    """A random tree of ``n`` unequal spheres, each touching its parent inside the
    roughness layer, with random velocities and spins: the set-up of the contact
    tests (friction, contact stresses, conservation).

    Parameters
    ----------
    seed : seed of the radii, the tree, the velocities and the spins
    n : number of spheres; radii uniform in [0.8, 1.2] [a]
    centre : the first sphere sits at (centre, centre, centre) [a]
    box : edge of the cube [a] (periodic in every direction)
    delta : roughness length delta_c [-]: a child's surface gap to its parent is
        uniform in (0.1, 0.8) delta a_e, with a_e = 2 a_i a_j / (a_i + a_j)
    speed : standard deviation of each velocity component [a/time] and spin
        component [1/time]
    rotation : whether the spheres carry spins (False: no spins, same positions
        and velocities)

    Returns
    -------
    lubdyn.state.State

    Examples
    --------
    >>> st = contact_cluster(seed=1, n=5)
    >>> st.n, float(st.radii.min()) >= 0.8, st.omegas.shape
    (5, True, (5, 3))
    """
    from ..box import Box
    from ..state import State

    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.8, 1.2, n)
    pos = [np.full(3, float(centre))]
    while len(pos) < n:
        k = len(pos)
        p = int(rng.integers(0, k))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        ae = 2 * radii[p] * radii[k] / (radii[p] + radii[k])
        x = pos[p] + (radii[p] + radii[k] + rng.uniform(0.1, 0.8) * delta * ae) * d
        if all(np.linalg.norm(x - q) > radii[m] + radii[k] + 1e-3 for m, q in enumerate(pos)
               if m != p):
            pos.append(x)
    velocities = speed * rng.normal(size=(n, 3))
    omegas = speed * rng.normal(size=(n, 3))
    if not rotation:
        return State.from_arrays(np.array(pos), radii, Box((box,) * 3, periodic_z=True),
                                 velocities=velocities, rotation=False)
    return State.from_arrays(np.array(pos), radii, Box((box,) * 3, periodic_z=True),
                             velocities=velocities, omegas=omegas)
