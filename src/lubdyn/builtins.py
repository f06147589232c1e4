"""The registries and the built-in components registered in them."""

from __future__ import annotations

from .integrators import Euler, Integrator, SemiImplicit, SemiImplicitPaper, VelocityVerlet
from .interactions import (
    BallMelroseLubrication,
    ConstantForce,
    DLVORepulsion,
    Interaction,
    WallLubrication,
)
from .interactions.near_field import NearFieldLubrication
from .interactions.near_field_wall import NearFieldWallLubrication
from .neighbours import BruteForce, CellList, NeighbourFinder
from .observables import (
    Diagnostics,
    EffectiveShearRate,
    IrvingKirkwoodStress,
    Momentum,
    Observable,
    StressControlled,
    VelocityProfile,
    WallStress,
)
from .registry import Registry

interactions = Registry("interactions", Interaction, "lubdyn.interactions")
integrators = Registry("integrators", Integrator, "lubdyn.integrators")
neighbours = Registry("neighbours", NeighbourFinder, "lubdyn.neighbours")
observables = Registry("observables", Observable, "lubdyn.observables")

REGISTRIES = {"interactions": interactions, "integrators": integrators,
              "neighbours": neighbours, "observables": observables}

for _name, _cls in [("lubrication", BallMelroseLubrication), ("repulsion", DLVORepulsion),
                    ("wall_lubrication", WallLubrication), ("constant_force", ConstantForce),
                    ("lubrication_near_field", NearFieldLubrication),
                    ("wall_lubrication_near_field", NearFieldWallLubrication)]:
    interactions.add(_name, _cls, origin="built-in")
for _name, _cls in [("semi_implicit", SemiImplicit), ("semi_implicit_paper", SemiImplicitPaper),
                    ("velocity_verlet", VelocityVerlet), ("euler", Euler)]:
    integrators.add(_name, _cls, origin="built-in")
for _name, _cls in [("cell_list", CellList), ("brute_force", BruteForce)]:
    neighbours.add(_name, _cls, origin="built-in")
for _name, _cls in [("stress", IrvingKirkwoodStress), ("wall_stress", WallStress),
                    ("shear_rate", EffectiveShearRate), ("velocity_profile", VelocityProfile),
                    ("diagnostics", Diagnostics), ("momentum", Momentum),
                    ("stress_control", StressControlled)]:
    observables.add(_name, _cls, origin="built-in")
