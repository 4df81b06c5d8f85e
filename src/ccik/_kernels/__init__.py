"""Compiled numba kernels: the one implementation of ccik's mathematics.

Every function here is ``numba.njit(cache=True)`` and works on small
float64 arrays passed in by the caller (no allocation in hot loops).
The NumPy-facing public API (``ccik.se3``, ``ccik.Robot``, ``ccik.solve``)
validates inputs and then calls these kernels; there is no second
implementation to keep in step.
"""
