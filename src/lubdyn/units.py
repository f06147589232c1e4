"""The package's one pint registry, the reduced unit system of a scene, and the
declaration of component parameters.

Reduced units
    Kernels see plain float64 numbers in *reduced* units. A scene written in
    reduced numbers fixes them itself: lengths in the reduced length unit ``a``
    (``"2.5 a"`` or just ``2.5``; the particle radius is 1 unless the scene says
    otherwise), the particle density 1 by default, and times as the numbers given
    imply. Such scenes are read exactly as written.

SI scenes
    A scene may instead state quantities in SI (``radius = "1 um"``,
    ``viscosity = "1 mPa*s"``). They are converted with the scene's own scales, a
    :class:`UnitSystem` (see :mod:`lubdyn.scene.scales` for how a scene picks them
    and ``docs/units.md`` for the rules): a reduced value is the SI value divided
    by ``L^l M^m T^t`` for a quantity of dimension length^l mass^m time^t. A bare
    number in an SI scene is refused where its meaning is ambiguous (a time, a
    viscosity, ... unless the scene states that scale in ``[units]``); bare lengths
    are always multiples of ``a``, bare zero is zero in any unit.

Parameter kinds
    Every scene parameter has a *kind* (``"length"``, ``"time"``,
    ``"dimensionless"``, ``"integer"``, ``"choice"``, ...), declared on the
    component class with :func:`param` (attrs classes) or a class-level mapping
    ``parameters = {"name": Param(...)}`` (plain classes). The scene loader derives
    conversion and validation from it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs
import numpy as np
import pint

from .errors import SceneError

ureg = pint.UnitRegistry()
# The reduced units. ``a`` is the reduced length unit (the particle radius, or the
# scene's stated length scale); tau_r and m_r the reduced time and mass units.
ureg.define("particle_radius = [reduced_length] = a")
ureg.define("reduced_time = [reduced_time] = tau_r")
ureg.define("reduced_mass = [reduced_mass] = m_r")
Q_ = ureg.Quantity

# ---------------------------------------------------------------------------- kinds

LENGTH, TIME, MASS, RATE, VELOCITY = "length", "time", "mass", "rate", "velocity"
VISCOSITY, FORCE, TORQUE, DENSITY = "viscosity", "force", "torque", "density"
STRESS = "stress"
DIMENSIONLESS = "dimensionless"
STIFFNESS, DAMPING = "stiffness", "damping"  # force/length, force/velocity (contact springs)
#: kinds that are not physical quantities
INTEGER, BOOLEAN, STRING, CHOICE, ANY = "integer", "boolean", "string", "choice", "any"

class _KindDimensions(dict):
    """Exponents ``(l, m, t)`` of length, mass and time of each physical kind. Its
    dimension is [length^l mass^m time^t]; its reduced value is the SI value over
    ``L^l M^m T^t`` (the scene's reduced units, :class:`UnitSystem`).

    Examples
    --------
    >>> from lubdyn.units import KIND_DIMENSIONS
    >>> KIND_DIMENSIONS["viscosity"], KIND_DIMENSIONS["dimensionless"]
    ((-1, 1, -1), (0, 0, 0))
    """


KIND_DIMENSIONS: dict[str, tuple[int, int, int]] = _KindDimensions({
    LENGTH: (1, 0, 0),
    TIME: (0, 0, 1),
    MASS: (0, 1, 0),
    RATE: (0, 0, -1),
    VELOCITY: (1, 0, -1),
    VISCOSITY: (-1, 1, -1),
    FORCE: (1, 1, -2),
    TORQUE: (2, 1, -2),
    DENSITY: (-3, 1, 0),
    STRESS: (-1, 1, -2),
    DIMENSIONLESS: (0, 0, 0),
    STIFFNESS: (0, 1, -2),
    DAMPING: (0, 1, -1),
})
#: an SI unit of each kind, for messages
SI_UNITS = {LENGTH: "um", TIME: "s", MASS: "kg", RATE: "1/s", VELOCITY: "m/s",
            VISCOSITY: "Pa*s", FORCE: "N", TORQUE: "N*m", DENSITY: "kg/m^3",
            STIFFNESS: "N/m", DAMPING: "N*s/m", STRESS: "Pa"}
#: kinds a parameter may have: the physical ones, their vectors (``"force-vector"``:
#: [x, y, z]; ``"force-vectors"``: a list of them), and the rest
KINDS = (*KIND_DIMENSIONS, *(f"{k}-vector" for k in KIND_DIMENSIONS),
         *(f"{k}-vectors" for k in KIND_DIMENSIONS), INTEGER, "integer-list", BOOLEAN,
         STRING, CHOICE, ANY)

_SI_DIMS = {"[length]": 0, "[mass]": 1, "[time]": 2}
_REDUCED_DIMS = {"[reduced_length]": 0, "[reduced_mass]": 1, "[reduced_time]": 2}
_BASE_NAMES = ("length", "mass", "time")


def _dimension_name(dims) -> str:
    for kind, d in KIND_DIMENSIONS.items():
        if tuple(dims) == d:
            return kind
    parts = [f"{n}^{e}" if e != 1 else n for n, e in zip(_BASE_NAMES, dims, strict=True) if e]
    return " ".join(parts) or DIMENSIONLESS


# ---------------------------------------------------------------------------- system


@attrs.frozen
class UnitSystem:
    """The SI size of a scene's reduced units.

    ``basis`` holds three SI quantities that fix the reduced units, each as
    ``(value, (l, m, t))`` (for example the radius ``(1e-6, (1, 0, 0))``, the density
    ``(1050, (-3, 1, 0))`` and the shear rate ``(10, (0, 0, -1))``): each is 1 in
    reduced units. Entries are None where the scene does not fix that scale.
    ``explicit`` names the base scales (``"length"``, ``"mass"``, ``"time"``) the
    scene states in ``[units]``; ``si_field`` is an SI value of the scene, quoted in
    messages. The default instance is a purely reduced scene.

    With ``defer``, :meth:`check_bare` collects its errors in ``deferred`` instead of
    raising them, so that the scene loader can report a more specific error (a
    wrong dimension, say) first and the ambiguity only when nothing else is wrong.

    Dimensions are triples ``(l, m, t)`` of [length], [mass] and [time] exponents
    (:data:`KIND_DIMENSIONS`); SI values are in m, kg and s.

    Examples
    --------
    Radius 1 um, density 1050 kg/m^3 and shear rate 10 1/s: the reduced time unit
    is 0.1 s and the viscosity unit ``rho a^2 gdot`` = 1.05e-8 Pa s.

    >>> from lubdyn.units import UnitSystem, to_reduced
    >>> units = UnitSystem(basis=((1e-6, (1, 0, 0)), (1050.0, (-3, 1, 0)),
    ...                           (10.0, (0, 0, -1))), si=True)
    >>> units.base_scales()["time"], f"{units.scale((-1, 1, -1)):.3g}"
    (0.1, '1.05e-08')
    >>> round(to_reduced("1 mPa*s", "viscosity", "fluid.viscosity", units))
    95238
    """

    basis: tuple = (None, None, None)
    si: bool = False
    explicit: frozenset = frozenset()
    si_field: str = ""
    #: base name -> what sets it (a field, for messages)
    set_by: Mapping = attrs.field(factory=dict)
    defer: bool = False
    deferred: list = attrs.field(factory=list, eq=False, repr=False)

    def _exponents(self, dims):
        """Powers of the basis quantities whose product has dimension ``dims``, or
        None if a scale it needs is unknown."""
        rows = [d for d in self.basis if d is not None]
        if not any(dims):
            return []
        if not rows:
            return None
        # integer powers of the known quantities (fewer than three suffice for some)
        mat = np.array([r[1] for r in rows], float).T  # columns: basis dimensions
        sol, *_ = np.linalg.lstsq(mat, np.array(dims, float), rcond=None)
        k = np.rint(sol)
        if not np.allclose(mat @ k, dims):
            return None
        return [(r[0], int(e)) for r, e in zip(rows, k, strict=True) if e]

    def scale(self, dims) -> float | None:
        """SI value of one reduced unit of dimension ``dims`` (l, m, t), or None."""
        exps = self._exponents(dims)
        if exps is None:
            return None
        return math.prod(v ** e for v, e in exps)

    def reduce(self, value: float, dims) -> float | None:
        """``value`` (SI, dimension ``dims``) in reduced units, or None if a scale it
        needs is unknown. Divides by (or multiplies with) the basis quantities one
        at a time, so a basis quantity itself becomes exactly 1 and ``dt * gdot``
        is a single rounding."""
        exps = self._exponents(dims)
        if exps is None:
            return None
        x = float(value)
        for v, e in exps:
            x = x / v ** e if e > 0 else x * v ** (-e)
        return x

    def base_scales(self) -> dict[str, float]:
        """``{"length": m, "mass": kg, "time": s}`` for the scales that are known."""
        out = {}
        for k, name in enumerate(_BASE_NAMES):
            dims = [0, 0, 0]
            dims[k] = 1
            s = self.scale(dims)
            if s is not None:
                out[name] = s
        return out

    def record(self) -> dict:
        """The ``units`` block of a resolved scene: the base scales in SI."""
        unit = {"length": "m", "mass": "kg", "time": "s"}
        return {name: f"{v!r} {unit[name]}" for name, v in self.base_scales().items()}

    def missing(self, dims) -> list[str]:
        """Base scales a quantity of dimension ``dims`` needs that are not known."""
        known = self.base_scales()
        return [n for n, e in zip(_BASE_NAMES, dims, strict=True) if e and n not in known]

    def check_bare(self, value: float, kind: str, field: str) -> None:
        """Refuse a bare non-zero number of a dimensional kind that an SI scene
        leaves ambiguous (any kind built on a mass or time scale not stated in
        ``[units]``; bare lengths are multiples of ``a``)."""
        dims = KIND_DIMENSIONS.get(kind)
        if not self.si or dims is None or value == 0 or not (dims[1] or dims[2]):
            return
        need = [n for n, e in zip(_BASE_NAMES, dims, strict=True) if e and n != "length"
                and n not in self.explicit]
        if not need:
            return
        unit = SI_UNITS[kind]
        red = "tau_r" if kind == TIME else f"reduced {kind} units"
        err = SceneError(field, f"{value!r} is a bare number, but the scene states SI "
                         f"quantities ({self.si_field}), so it is unclear whether it is in "
                         f"SI or in reduced units.",
                         f"write it with a unit ('{value!r} {unit}'), or in reduced units "
                         f"throughout, or state the scene's {' and '.join(need)} scale in "
                         f"[units] to read bare {kind} values in {red}.")
        if not self.defer:
            raise err
        self.deferred.append(err)


#: a scene written in reduced numbers
REDUCED = UnitSystem()


def parse_quantity(value, field: str):
    """``value`` as a pint Quantity (or a plain float), with SceneErrors for junk."""
    if isinstance(value, bool):
        raise SceneError(field, f"expected a number or a quantity, got {value!r}.")
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, pint.Quantity):
        return value
    if isinstance(value, str):
        try:
            q = ureg.Quantity(value.strip())
        except Exception as exc:  # pint raises several types
            raise SceneError(field, f"cannot read {value!r} as a quantity ({exc}).",
                             "write a number, or a number and a unit such as '2.5 a'.") from None
        return q
    raise SceneError(field, f"expected a number or a quantity, got {type(value).__name__}.")


def split_dimensions(q, field: str):
    """``(si, reduced)`` exponent triples (length, mass, time) of a quantity."""
    si, red = [0, 0, 0], [0, 0, 0]
    for name, e in dict(q.dimensionality).items():
        if name in _SI_DIMS:
            si[_SI_DIMS[name]] += int(round(e))
        elif name in _REDUCED_DIMS:
            red[_REDUCED_DIMS[name]] += int(round(e))
        else:
            raise SceneError(field, f"{q} has a dimension ({name}) lubdyn does not use.",
                             "give lengths, masses and times only.")
    return tuple(si), tuple(red)


def to_reduced(value, kind: str, field: str, system: UnitSystem = REDUCED) -> float:
    """Convert a scene value to a float in reduced units.

    Parameters
    ----------
    value : number, str or pint.Quantity
        ``8.46`` (a bare number), ``"2.5 a"``, ``"1 mPa*s"``, ``Q_(3, "a")``.
    kind : str
        A physical kind of :data:`KIND_DIMENSIONS`, or ``"any"`` (convert a
        quantity by its own dimension, take bare numbers as they are).
    field : dotted scene field, used in error messages
    system : the scene's scales (default: a reduced scene, where SI quantities are
        refused because nothing says how large ``a`` is)

    Raises
    ------
    SceneError
        For an unparsable value, a wrong dimension, an SI value whose scale the
        scene does not fix, or a bare number an SI scene leaves ambiguous.

    Examples
    --------
    >>> from lubdyn.units import to_reduced
    >>> to_reduced("2.5 a", "length", "interactions[0].cutoff")
    2.5
    >>> to_reduced(8.46, "viscosity", "fluid.viscosity")
    8.46
    """
    q = parse_quantity(value, field)
    want = KIND_DIMENSIONS.get(kind)
    if want is None and kind != ANY:
        raise SceneError(field, f"unknown quantity kind {kind!r}.")
    if not isinstance(q, pint.Quantity) or q.dimensionless:
        x = q if not isinstance(q, pint.Quantity) else float(q.to("dimensionless").magnitude)
        if kind != ANY:
            system.check_bare(x, kind, field)
        return float(x)
    if kind == DIMENSIONLESS:
        raise SceneError(field, f"expected a plain number, got {value!r} with units.",
                         "drop the unit: this parameter is a pure number.")
    si, red = split_dimensions(q, field)
    total = tuple(a + b for a, b in zip(si, red, strict=True))
    if want is not None and total != want:
        raise SceneError(field, f"{value!r} has dimension {_dimension_name(total)}, expected "
                         f"a {kind}.", f"give it in {kind} units (e.g. '{SI_UNITS[kind]}' in "
                         "an SI scene), or as a plain reduced number.")
    mag = float(q.to_base_units().magnitude)
    if not any(si):
        return mag
    x = system.reduce(mag, si) if system.si else None
    if x is None:
        if not system.si:
            raise SceneError(field, f"{value!r} is an SI quantity, but nothing fixes the "
                             "scene's scales.", "write it in reduced units.")
        miss = system.missing(si)
        hint = {"length": "give [particles] radius in SI (e.g. '1 um')",
                "mass": "give [particles] density in SI (e.g. '1050 kg/m^3')",
                "time": "give [flow] shear_rate in SI (e.g. '10 1/s') or shear_stress "
                        "with [fluid] viscosity in SI, or both [fluid] "
                        "viscosity and [particles] density"}
        raise SceneError(field, f"converting {value!r} needs the scene's "
                         f"{' and '.join(miss)} scale, which the scene does not fix.",
                         "; ".join(hint[m] for m in miss) + "; or state it in [units]; or "
                         "write the scene in reduced numbers throughout.")
    return x


# ---------------------------------------------------------------------------- params

#: the attrs metadata key holding a field's :class:`Param`
PARAM_KEY = "lubdyn.param"


@attrs.frozen
class Param:
    """What a scene parameter is: its kind, a sentence of documentation, and for
    ``"choice"`` the accepted strings; ``low``/``high`` bound an integer or number
    (inclusive; None: unbounded).

    The kind sets the units: a physical kind (``"length"`` [length], ``"viscosity"``
    [mass/(length time)], ..., :data:`KIND_DIMENSIONS`) reaches the component as a
    float in reduced units (:func:`to_reduced`); the other kinds carry no unit.
    ``low`` and ``high`` are in the reduced units of the kind. An unknown kind, or
    choices on a kind other than ``"choice"``, raise ValueError.

    Examples
    --------
    >>> from lubdyn.units import Param
    >>> Param("choice", "the solver", choices=["gauss-seidel", "jacobi"]).choices
    ('gauss-seidel', 'jacobi')
    >>> Param("lenght")
    Traceback (most recent call last):
    ...
    ValueError: unknown parameter kind 'lenght'; use one of ...
    """

    kind: str
    doc: str = ""
    choices: tuple = attrs.field(default=(), converter=tuple)
    low: float | None = None
    high: float | None = None

    def __attrs_post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown parameter kind {self.kind!r}; use one of "
                             f"{', '.join(KINDS)}")
        if (self.kind == CHOICE) != bool(self.choices):
            raise ValueError("a 'choice' parameter needs its choices (and only it has them)")


def param(kind: str, *, doc: str = "", choices=(), low=None, high=None, **field_kwargs):
    """Declare a component parameter: an :func:`attrs.field` carrying a
    :class:`Param` in its metadata.

    ``field_kwargs`` go to :func:`attrs.field` (``default``, ``converter``,
    ``validator``, ...). Plain (non-attrs) classes declare the same records in a
    class attribute ``parameters = {"dt": Param("time", "time step")}``.

    The ``kind`` fixes the units (:class:`Param`): the scene loader converts a
    ``"length"`` given as ``"2.5 a"`` or ``"2.5 um"`` to a float in reduced [length]
    units for the component; the default is in reduced units too.

    Examples
    --------
    >>> import attrs
    >>> from lubdyn.units import PARAM_KEY, param
    >>> @attrs.define
    ... class Repulsion:
    ...     cutoff: float = param("length", default=3.0, doc="centre-distance cut-off")
    >>> Repulsion().cutoff, attrs.fields(Repulsion).cutoff.metadata[PARAM_KEY].kind
    (3.0, 'length')
    """
    meta = dict(field_kwargs.pop("metadata", None) or {})
    meta[PARAM_KEY] = Param(kind, doc, choices, low, high)
    return attrs.field(metadata=meta, **field_kwargs)
