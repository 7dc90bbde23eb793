"""repetita: robot motions that are learned once and then run open-loop.

The package is organised along the data flow of ``docs/architecture.md``:
arm models (:mod:`repetita.models`) give periodic cycles (:mod:`repetita.cycles`),
whose stability is analysed (:mod:`repetita.floquet`), certified against model
error (:mod:`repetita.robust`), designed (:mod:`repetita.design`) and learned on a
plant (:mod:`repetita.plants`) by repetitive control (:mod:`repetita.rc`) or
iterative learning control (:mod:`repetita.ilc`).
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
