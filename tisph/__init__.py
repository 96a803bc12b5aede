"""tisph: energy-form and standard SPH in Taichi.

The library never calls ``ti.init`` at import; :mod:`tisph.backend` does that once.
"""

__version__ = "0.2.0"
