"""Layer 1 — generic writers: PNG plots (:mod:`.plots`) and ParaView VTK files (:mod:`.vtk`).

Arrays in, files out (written atomically through :mod:`stageio`); they know nothing of the model.

May import: :mod:`stageio`, numpy, matplotlib.  Nothing else of ``dem``.
"""
