"""The reusable interaction contracts: every built-in passes, broken laws are caught."""

from typing import ClassVar

import attrs
import numpy as np
import pytest

import lubdyn
from lubdyn.interactions import (
    BallMelroseLubrication,
    ConstantForce,
    DLVORepulsion,
    Interaction,
    WallLubrication,
)
from lubdyn.interactions.base import PAIR_FORCE, PAIR_RESISTANCE, WALL_RESISTANCE
from lubdyn.testing.contracts import (
    InteractionContract,
    check_conservation,
    check_pair_force,
    check_pair_resistance,
    check_pair_update,
    check_roles,
    check_wall_resistance,
    run_all_contracts,
)

ETA = 8.46

# --------------------------------------------------------------------------- built-ins


@pytest.mark.parametrize("name, params, expected", [
    ("lubrication", {"viscosity": ETA}, {"pair_resistance", "pair_update", "conservation"}),
    ("lubrication", {"viscosity": 1.0, "cutoff": 2.5, "regularisation": 1e-2},
     {"pair_resistance", "pair_update", "conservation"}),
    ("repulsion", {"f0": 8.4318e-3}, {"pair_force", "wall_force", "conservation"}),
    ("repulsion", {"f0": 1e-2, "tau": 100, "walls": False}, {"pair_force", "conservation"}),
    ("wall_lubrication", {"viscosity": ETA}, {"wall_resistance"}),
    ("wall_lubrication", {"viscosity": 1.0, "gap_cutoff": 0.5}, {"wall_resistance"}),
    ("constant_force", {"force": (0.0, 0.0, -1.0)}, {"body_force"}),
])
def test_builtins_pass_their_contracts(name, params, expected):
    law = lubdyn.interactions.get(name)(**params)
    done = run_all_contracts(law)
    assert expected <= set(done)


def test_repulsion_conserves_momentum_where_it_acts():
    # gaps of 2e-3 a: the tau = 1000 force is strong there, so the check is not vacuous
    check_conservation(DLVORepulsion(8.4318e-3, tau=1000.0), gap=2e-3)


class TestBallMelroseContract(InteractionContract):
    """The pytest base class, as a plugin would use it."""

    def make_law(self):
        return BallMelroseLubrication(ETA, cutoff=3.0)


class TestRepulsionContract(InteractionContract):
    radii = ((1.0, 1.0), (0.5, 2.0))

    def make_law(self):
        return DLVORepulsion(8.4318e-3, tau=100.0)


class TestWallLubricationContract(InteractionContract):
    def make_law(self):
        return WallLubrication(ETA)


class TestConstantForceContract(InteractionContract):
    def make_law(self):
        return ConstantForce(force=(1.0, 0.0, 0.0), particles=(0, 3))


# --------------------------------------------------------------------------- broken laws


def _leading(s, ai, aj, eta=1.0):
    """Leading squeeze term 6 pi eta (a_i a_j/(a_i + a_j))^2 / s, held below 1e-3 a_e."""
    red = ai * aj / (ai + aj)
    return 6 * np.pi * eta * red**2 / np.maximum(s, 2e-3 * red)


@attrs.frozen
class _Base(Interaction):
    roles: ClassVar[frozenset[str]] = frozenset({PAIR_RESISTANCE})
    regularisation: float = 1e-3

    def pair_reach(self):
        return 3.0

    def max_gap(self):
        return 1.0

    def _inside(self, pairs):
        ae = 2 * pairs.ai * pairs.aj / (pairs.ai + pairs.aj)
        return (pairs.r < 1.5 * (pairs.ai + pairs.aj)) & (pairs.s <= ae)

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        out.squeeze += np.where(on, _leading(pairs.s, pairs.ai, pairs.aj), 0.0)


class _Good(_Base):
    pass


class _NonSymmetric(_Base):
    """Uses a_i where the harmonic mean belongs: (i, j) and (j, i) differ."""

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        out.squeeze += np.where(on, 3 * np.pi * pairs.ai**2 / np.maximum(pairs.s, 1e-3), 0.0)


class _Negative(_Base):
    """A shear resistance ln(a/s) evaluated beyond s = a: negative near the cut-off."""

    def max_gap(self):
        return np.inf

    def add_pair_resistance(self, pairs, state, out):
        super().add_pair_resistance(pairs, state, out)
        on = pairs.r < 1.5 * (pairs.ai + pairs.aj)
        ae = 2 * pairs.ai * pairs.aj / (pairs.ai + pairs.aj)
        out.shear += np.where(on, np.pi * ae * np.log(ae / np.maximum(pairs.s, 1e-3 * ae)), 0.0)


class _Leaky(_Base):
    """Forgets its own cut-off: acts on every pair handed to it."""

    def add_pair_resistance(self, pairs, state, out):
        out.squeeze += _leading(pairs.s, pairs.ai, pairs.aj)


class _NotRegularised(_Base):
    """Claims a regularisation gap but keeps diverging below it."""

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        red = pairs.ai * pairs.aj / (pairs.ai + pairs.aj)
        out.squeeze += np.where(on, 6 * np.pi * red**2 / np.maximum(pairs.s, 1e-9), 0.0)


class _Assigns(_Base):
    """Overwrites the arrays instead of adding to them."""

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        out.squeeze[:] = np.where(on, _leading(pairs.s, pairs.ai, pairs.aj), 0.0)


class _HiddenVelocity(_Base):
    """Reads the velocities without declaring velocity_dependent."""

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        v = state.velocities[pairs.i] - state.velocities[pairs.j]
        out.squeeze += np.where(on, _leading(pairs.s, pairs.ai, pairs.aj)
                                * (1 + np.abs(np.einsum("ij,ij->i", v, pairs.e))), 0.0)


class _IgnoresShift(_Base):
    """Velocity-dependent, but forgets the Lees-Edwards image velocity."""

    velocity_dependent: ClassVar[bool] = True

    def add_pair_resistance(self, pairs, state, out):
        on = self._inside(pairs)
        v = state.velocities[pairs.i] - state.velocities[pairs.j]
        vn = np.abs(np.einsum("ij,ij->i", v, pairs.e))
        out.squeeze += np.where(on, _leading(pairs.s, pairs.ai, pairs.aj) / (1 + vn), 0.0)


class _Mutates(_Base):
    """Changes the state it should only read."""

    def add_pair_resistance(self, pairs, state, out):
        super().add_pair_resistance(pairs, state, out)
        state.velocities[pairs.i] *= 0.5


@attrs.frozen
class _Unimplemented(Interaction):
    roles: ClassVar[frozenset[str]] = frozenset({PAIR_RESISTANCE, WALL_RESISTANCE})

    def pair_reach(self):
        return 3.0

    def add_pair_resistance(self, pairs, state, out):
        pass


@attrs.frozen
class _BadStiffness(Interaction):
    """A repulsion whose stiffness has the wrong sign."""

    roles: ClassVar[frozenset[str]] = frozenset({PAIR_FORCE})

    def pair_reach(self):
        return 3.0

    def add_pair_force(self, pairs, state, out):
        on = pairs.r < 1.5 * (pairs.ai + pairs.aj)
        out.force += np.where(on, np.exp(-10 * pairs.s), 0.0)
        out.stiffness += np.where(on, -10 * np.exp(-10 * pairs.s), 0.0)


def test_a_correct_example_law_passes():
    assert "conservation" in run_all_contracts(_Good())


@pytest.mark.parametrize("law, check, match", [
    (_NonSymmetric(), check_pair_resistance, "symmetry"),
    (_Negative(), check_pair_resistance, "non-negative"),
    (_Leaky(), check_pair_resistance, "cut-off"),
    (_NotRegularised(), check_pair_resistance, "regularisation"),
    (_Assigns(), check_pair_resistance, "assigned, not added"),
    (_HiddenVelocity(), check_pair_resistance, "velocity_dependent"),
    (_IgnoresShift(), check_pair_resistance, "Lees-Edwards"),
    (_Mutates(), check_pair_resistance, "changed the state"),
    (_Unimplemented(), check_roles, "does not implement add_wall_resistance"),
    (_BadStiffness(), check_pair_force, "stiffness"),
])
def test_broken_laws_are_caught(law, check, match):
    with pytest.raises(AssertionError, match=match):
        check(law)
    with pytest.raises(AssertionError):
        run_all_contracts(law)


def test_messages_name_the_law_and_the_pair():
    with pytest.raises(AssertionError) as info:
        check_pair_resistance(_NonSymmetric())
    msg = str(info.value)
    assert "_NonSymmetric" in msg and "radii (1, 0.5)" in msg and "(j, i)" in msg


def test_non_interactions_are_rejected():
    with pytest.raises(AssertionError, match="not a lubdyn Interaction"):
        check_roles(object())


def test_pair_update_check_uses_the_law_coefficients():
    # the closed-form update is exact for any non-negative coefficients
    check_pair_update(_Good(), n_cases=5)
    check_pair_update(BallMelroseLubrication(ETA), n_cases=5, radii=((2.0, 0.5),))


def test_wall_check_catches_a_negative_tangential_resistance():
    @attrs.frozen
    class BadWall(Interaction):
        roles: ClassVar[frozenset[str]] = frozenset({WALL_RESISTANCE})

        def wall_reach(self):
            return 1.5  # ln(a/h) < 0 beyond h = a

        def add_wall_resistance(self, walls, state, out):
            on = walls.h < 1.5 * walls.a
            g = np.maximum(walls.h, 1e-3 * walls.a)
            out.normal += np.where(on, 6 * np.pi * walls.a**2 / g, 0.0)
            out.tangential += np.where(on, 3.2 * np.pi * walls.a * np.log(walls.a / g), 0.0)

    with pytest.raises(AssertionError, match="tangential .* < 0"):
        check_wall_resistance(BadWall())
