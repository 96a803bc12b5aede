"""sph.reconstruct = linear: viscosity on velocities reconstructed to each pair's midpoint
(Frontiere, Raskin & Owen 2017; Rosswog 2020) vanishes in a linear flow and stays in shocks."""
import numpy as np
import pytest

from tisph.ics.lattice import cubic_lattice
from tisph.simulation import SimConfig, Simulation
from tisph.state import ParticleState, support_radius


def _shear(reconstruct, formulation):
    n = 24
    x = cubic_lattice([n, n], 0.0, 1.0)
    m = np.full(len(x), 1.0 / n ** 2)
    v = np.zeros_like(x)
    v[:, 0] = 0.3 * x[:, 1]  # uniform shear vx = S y (linear away from the y boundary)
    state = ParticleState(x=x, v=v, m=m, u=np.full(len(x), 1.5), h=support_radius(m, 1.3, 2), box=np.ones(2))
    sim = Simulation(state, SimConfig(formulation=formulation, kernel="wendland_c2", eta=1.3, alpha=1.0,
                                      fixed_h=True, reconstruct=reconstruct))
    sim.initialise()
    d = sim.derived()
    s = sim.state()
    interior = np.abs(s.x[:, 1] - 0.5) < 0.5 - 2.5 * s.h.max()
    return d["udot"][interior], interior.sum()


@pytest.mark.parametrize("formulation", ["standard", "energy"])
def test_a_uniform_shear_is_not_heated_with_reconstruction_and_is_without(formulation):
    plain, count = _shear("none", formulation)
    reconstructed, _ = _shear("linear", formulation)
    assert count > 100
    assert np.max(np.abs(reconstructed)) < 1e-12
    assert np.min(plain) > 1e-4  # every particle is heated by the shear without it


@pytest.mark.parametrize("formulation", ["standard", "energy"])
def test_sod_keeps_its_shock_with_reconstruction(formulation):
    import tisph

    errors = {}
    for reconstruct in ("none", "linear"):
        with tisph.scene("sod", formulation=formulation, set={"sph.reconstruct": reconstruct}) as run:
            run.advance(run.params["run.t_end"])
            errors[reconstruct] = run.errors()[formulation]["L1_rho"]
    # the shock is still captured: no worse than 15% above the plain viscosity's error
    assert errors["linear"] < 1.15 * errors["none"], errors
