"""Layer 0 — numba kernels, private to the package.

The bond law (:mod:`.bond`), the contact pass and step loop (:mod:`.integrate`), the rigid
rollers' contact (:mod:`.roller`) and the cell lists (:mod:`.cells`).  Plain arrays and floats
in, SI units, no validation, no configuration, no I/O.

May import: numpy, numba, and other modules of this package.  Nothing else of ``dem``.
"""
