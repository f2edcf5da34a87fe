"""Layer 7 — diagnosis of a flexure test: when simulation and record differ, locate the mismatch,
name the missing physics, model it, show the fit improve.

The simulator is a plug-in (:class:`~dem.diagnosis.simulator.Simulator`): the fast cohesive-hinge
surrogate :class:`~dem.diagnosis.hinge.HingeSimulator` or the DEM itself
(:class:`~dem.diagnosis.dem_simulator.DemSimulator`).  Each candidate missing effect is one
module of :mod:`dem.diagnosis.effects`.

May import: layers 0–6.

    from dem.diagnosis import diagnose, HingeSimulator
    d = diagnose("data/records/synthetic_L1", HingeSimulator(), references=[...])
    print(d.effect, d.parameters); d.to_json()
"""
from .core import Diagnosis, calibrate_references, diagnose
from .hinge import HingeSimulator
from .simulator import SimCurve, SimInput, Simulator, measure

__all__ = ["diagnose", "Diagnosis", "calibrate_references", "HingeSimulator", "SimInput", "SimCurve",
           "Simulator", "measure"]
