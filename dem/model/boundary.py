"""Prescribed-motion boundary conditions for :class:`dem.model.simulation.Simulation`.

:class:`PrescribedGroup` is YADE's "glued layer" of ``fourpoint_cpm.py``: a set of spheres whose
chosen translational DOFs are blocked (``State.blockedDOFs``, e.g. ``'z'``) and whose velocity on
those DOFs is set to ``speed(t) · direction`` every ``update_every`` steps (a ``PyRunner`` after
``NewtonIntegrator``), at t = step · dt.  The other DOFs (horizontal motion, rotation) stay free.
With a shared speed every member moves alike: the group behaves like a rigid, well-seated
bearing in the blocked direction.  The speed is a piecewise-linear function of time given by
``times`` / ``speeds`` (constant beyond the ends).

Rigid bodies (cylinders, plates) come later as external forces: ``Simulation.ext_force`` /
``ext_torque`` are added to the contact forces of each sphere in every step and can be updated
between ``Simulation.run`` chunks (e.g. ``run(1, ...)`` with a Python or numba contact routine).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["PrescribedGroup", "BoundaryError", "ramp"]


class BoundaryError(ValueError):
    """Invalid boundary-condition definition."""


_DOF = {"x": 1, "y": 2, "z": 4, "rx": 8, "ry": 16, "rz": 32}


def _mask(dofs: str) -> int:
    m = 0
    for d in dofs.replace(",", "").replace(" ", ""):
        if d not in _DOF:
            raise BoundaryError(f"unknown DOF {d!r} in {dofs!r}; use x, y, z (translations)")
        if d.startswith("r"):
            raise BoundaryError("rotational DOFs cannot be prescribed by a PrescribedGroup")
        m |= _DOF[d]
    if m == 0:
        raise BoundaryError("dofs: at least one of x, y, z must be blocked")
    return m


def ramp(speed: float, t_ramp: float):
    """(times, speeds) of a linear ramp from 0 to ``speed`` over ``t_ramp`` seconds, then constant
    (YADE script: ``v = vel * min(1, O.time / t_ramp)``)."""
    if t_ramp <= 0:
        return np.array([0.0]), np.array([float(speed)])
    return np.array([0.0, float(t_ramp)]), np.array([0.0, float(speed)])


@dataclass
class PrescribedGroup:
    """Spheres moving together on the blocked DOFs with a prescribed speed.

    indices : sphere indices (caller order of the Simulation)
    direction : (3,) unit vector of the motion (components on unblocked DOFs are ignored)
    times, speeds : piecewise-linear speed [m/s] as a function of time [s]
    dofs : blocked translational DOFs, e.g. ``"z"`` or ``"xyz"``
    update_every : steps between velocity updates (YADE script: 10)
    start_step : first step (0-based) at whose end the velocity is updated; default
        ``update_every`` (a YADE ``PeriodicEngine`` first runs at iter = iterPeriod); 0 for an engine
        that acts every step from the first (e.g. ``UniaxialStrainer``)
    """

    indices: np.ndarray
    direction: tuple = (0.0, 0.0, -1.0)
    times: np.ndarray = field(default_factory=lambda: np.array([0.0]))
    speeds: np.ndarray = field(default_factory=lambda: np.array([0.0]))
    dofs: str = "z"
    update_every: int = 1
    name: str = ""
    start_step: int | None = None

    def __post_init__(self):
        self.indices = np.unique(np.asarray(self.indices, dtype=np.int64))
        if self.indices.size == 0:
            raise BoundaryError(f"group {self.name!r}: no spheres")
        self.direction = np.asarray(self.direction, dtype=np.float64).reshape(3)
        self.times = np.atleast_1d(np.asarray(self.times, dtype=np.float64))
        self.speeds = np.atleast_1d(np.asarray(self.speeds, dtype=np.float64))
        if self.times.shape != self.speeds.shape:
            raise BoundaryError(f"group {self.name!r}: times and speeds differ in length")
        if np.any(np.diff(self.times) <= 0):
            raise BoundaryError(f"group {self.name!r}: times must increase strictly")
        if not (np.all(np.isfinite(self.times)) and np.all(np.isfinite(self.speeds))
                and np.all(np.isfinite(self.direction))):
            raise BoundaryError(f"group {self.name!r}: non-finite times/speeds/direction")
        self.dof_mask = _mask(self.dofs)
        if int(self.update_every) < 1:
            raise BoundaryError(f"group {self.name!r}: update_every must be >= 1")
        self.update_every = int(self.update_every)

    def speed_at(self, t: float) -> float:
        """Prescribed speed at time t [m/s]."""
        return float(np.interp(t, self.times, self.speeds))

    # measurements -------------------------------------------------------------------------
    def mean_position(self, sim, axis: int = 2) -> float:
        """Mean coordinate of the group's spheres [m]."""
        return float(sim.pos[sim.internal_index(self.indices), axis].mean())

    def reaction(self, sim, axis: int = 2) -> float:
        """Sum of the contact forces on the group's spheres along ``axis`` in the last step [N]
        (the bearing supplies the opposite force)."""
        return float(sim.force[sim.internal_index(self.indices), axis].sum())
