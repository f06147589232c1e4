"""Observables."""

from .base import Observable, SampleContext
from .diagnostics import Diagnostics, Momentum
from .shear_rate import EffectiveShearRate, VelocityProfile
from .stress import IrvingKirkwoodStress, WallStress
from .stress_control import StressControlled

__all__ = ["Observable", "SampleContext", "Diagnostics", "Momentum", "EffectiveShearRate",
           "VelocityProfile", "IrvingKirkwoodStress", "WallStress",
           "StressControlled"]
