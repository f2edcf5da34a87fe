"""The simulators a diagnosis can use, by name: one factory for the command line, the workflow
and the benchmarks."""
from __future__ import annotations

from .simulator import Simulator

__all__ = ["SIMULATORS", "make_simulator"]


#: the simulators a diagnosis can use, by the name the command line and the workflow config give
SIMULATORS = ("hinge", "dem")


def make_simulator(name: str, **options) -> Simulator:
    """The simulator called ``name`` (one of :data:`SIMULATORS`), built with ``options``.

    ``hinge``: the cohesive-hinge surrogate (no options).  ``dem``: the DEM flexure run,
    :class:`dem.diagnosis.dem_simulator.DemSimulator` (options: ``radius_mm``, ``cache_dir``,
    ``threads``, ``calibration_h5``; options set to None take the simulator's defaults).
    Raises ValueError naming the known simulators for any other name."""
    if name == "hinge":
        from .hinge import HingeSimulator

        return HingeSimulator()
    if name == "dem":
        from .dem_simulator import DemSimulator

        return DemSimulator(**{k: v for k, v in options.items() if v is not None})
    raise ValueError(f"simulator {name!r}: unknown simulator; available: {', '.join(SIMULATORS)}")
