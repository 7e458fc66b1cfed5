"""Vehicle model: parameter sets, bodies and frames, suspension elements, quasi-static solver."""

from .params import VehicleParams, available_vehicles, load_vehicle
from .steady import (
    QuasiStaticModel,
    QuasiStaticStepper,
    RouteResult,
    SteadyResult,
    march_route,
    static_equilibrium,
    steady_curving,
)

__all__ = [
    "QuasiStaticModel",
    "QuasiStaticStepper",
    "RouteResult",
    "SteadyResult",
    "VehicleParams",
    "available_vehicles",
    "load_vehicle",
    "march_route",
    "static_equilibrium",
    "steady_curving",
]
