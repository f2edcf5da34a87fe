"""Layer 1 — the model: material parameters with units and validation, the simulation.

:mod:`.cpm` (CPM parameters and the validating wrapper of the bond law), :mod:`.simulation`
(:class:`~dem.model.simulation.Simulation`: state, contacts, rollers, the call into the
kernels), :mod:`.boundary` (prescribed groups and speed programs), :mod:`.concrete` (concrete
as a material: fib Model Code 2010 relations, Abrams' law, absolute volume of a mix) and
:mod:`.constants` (physical constants, one place), :mod:`.mapping` (parameter records from
mappings: unknown keys refused by name).

May import: :mod:`dem.kernels`.
"""
