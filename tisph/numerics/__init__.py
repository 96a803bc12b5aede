"""The numerics: kernels, the neighbour grid, the particle store, the formulations (one module each,
formulations/), viscosity, conductivity, the integrator and the engine that runs their passes
(docs/architecture.md).  Nothing here imports the output, the scenes or the command line."""
