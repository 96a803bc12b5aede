"""Several materials: the equations of state (tisph.numerics.eos), the per-particle material id
and the formulations with a gamma per particle (docs/physics.md, "Several materials")."""
import dataclasses

import numpy as np
import pytest

from tisph.numerics import eos
from tisph.numerics.formulations import FORMULATIONS
from tisph.numerics.simulation import SimConfig, Simulation
from tisph.numerics.state import ParticleState, support_radius
from tisph.output import checkpoint, io
from tisph.params import Parameters


def test_ideal_gas_round_trip():
    gas = eos.equation_of_state("ideal", gamma=1.4)
    rho, P = np.array([1.0, 0.125]), np.array([1.0, 0.1])
    u = gas.internal_energy(rho, P)
    assert np.allclose(gas.pressure(rho, u), P, rtol=1e-15)
    assert np.allclose(gas.sound_speed(rho, u), np.sqrt(1.4 * P / rho), rtol=1e-15)
    assert eos.as_material(gas.record()) == gas


def test_bad_equations_of_state_refused():
    with pytest.raises(ValueError, match="unknown equation of state 'stiff'"):
        eos.equation_of_state("stiff", gamma=1.4)
    with pytest.raises(ValueError, match="gamma > 1"):
        eos.IdealGas(1.0)


def test_material_parameters_and_table():
    declared = eos.material_parameters((eos.IdealGas(1.4), eos.IdealGas(5.0 / 3.0)))
    assert list(declared) == ["eos1.gamma"] and declared["eos1.gamma"].default == 5.0 / 3.0
    params = Parameters({"eos.gamma": 1.4, "eos1.gamma": 1.5})
    table = eos.material_table(params, 2)
    assert table == (eos.IdealGas(1.4), eos.IdealGas(1.5))
    array = eos.table_array(table)
    assert array.shape == (eos.MAX_MATERIALS, len(eos.TABLE_COLUMNS))
    assert array[1, eos.TABLE_COLUMNS.index("gamma_minus_1")] == 1.5 - 1.0


# -- the engine with several materials -------------------------------------------------------------

AIR, HELIUM = eos.IdealGas(1.4), eos.IdealGas(5.0 / 3.0)


def two_gamma(formulation: str, gammas=(1.4, 5.0 / 3.0), **options) -> SimConfig:
    """An inviscid run of two ideal gases (alpha = 0 unless given)."""
    options.setdefault("alpha", 0.0)
    return SimConfig(formulation=formulation, gamma=gammas[0], materials=tuple(map(eos.IdealGas, gammas)),
                     **options)


def random_state(dim: int, seed: int = 1) -> ParticleState:
    """A jittered periodic lattice, random velocities and energies, materials 0 and 1 at random."""
    rng = np.random.default_rng(seed)
    side = 40 if dim == 1 else 12
    grid = np.stack(np.meshgrid(*[np.arange(side)] * dim, indexing="ij"), -1).reshape(-1, dim)
    x = (grid + 0.5 + 0.2 * rng.uniform(-1, 1, grid.shape)) / side
    n = x.shape[0]
    m = rng.uniform(0.5, 1.5, n) / n
    h = support_radius(np.full(n, 1.0 / n), 1.2, dim)
    return ParticleState(x=x, v=0.3 * rng.normal(size=(n, dim)), m=m, u=rng.uniform(0.5, 2.0, n), h=h,
                         box=np.ones(dim), material=rng.integers(0, 2, n))


def derivatives(sim: Simulation) -> tuple:
    d = sim.derived()
    return d["acc"].reshape(sim.n, sim.dim), d["udot"]


@pytest.mark.parametrize("dim", [1, 2])
@pytest.mark.parametrize("formulation", list(FORMULATIONS))
def test_one_force_pass_conserves_momentum_and_energy(formulation, dim):
    state = random_state(dim)
    with Simulation(state, two_gamma(formulation)) as sim:
        sim.initialise()
        acc, udot = derivatives(sim)
        s = sim.state()
    force = s.m[:, None] * acc
    momentum = np.abs(force.sum(axis=0)).max() / np.abs(force).sum()
    power = s.m * np.sum(s.v * acc, axis=1)
    heating = s.m * udot
    energy = abs(power.sum() + heating.sum()) / (np.abs(power).sum() + np.abs(heating).sum())
    assert momentum < 1e-12
    assert energy < 1e-12


@pytest.mark.parametrize("formulation", list(FORMULATIONS))
def test_two_materials_of_one_gamma_are_the_single_material_run(formulation):
    state = random_state(1, seed=2)
    with Simulation(state, two_gamma(formulation, (1.4, 1.4))) as sim:
        sim.initialise()
        acc2, udot2 = derivatives(sim)
        P2 = sim.derived()["P"]
    single = dataclasses.replace(two_gamma(formulation), materials=())
    state.material = None
    with Simulation(state, single) as sim:
        sim.initialise()
        acc1, udot1 = derivatives(sim)
        P1 = sim.derived()["P"]
    assert np.allclose(acc2, acc1, rtol=0, atol=1e-12 * np.abs(acc1).max())
    assert np.allclose(udot2, udot1, rtol=0, atol=1e-12 * np.abs(udot1).max())
    assert np.allclose(P2, P1, rtol=1e-12, atol=0)


def test_material_ids_follow_their_particles_and_restart_bit_for_bit(tmp_path):
    ordered = random_state(1, seed=3)
    order = np.random.default_rng(3).permutation(ordered.n)  # the first cell sort reorders them
    state = ParticleState(ordered.x[order], ordered.v[order], ordered.m[order], ordered.u[order],
                          ordered.h[order], ordered.box, ids=ordered.ids[order],
                          material=ordered.material[order])
    by_id = dict(zip(state.ids, state.material))
    a = Simulation(state, two_gamma("energy"))
    for _ in range(5):
        a.step()
    s = a.state()
    assert not np.array_equal(a.store_state().ids, state.ids)
    assert np.array_equal(s.material, [by_id[i] for i in s.ids])
    snapshot = io.load(checkpoint.write_simulation_snapshot(tmp_path / "snapshot_0001.hdf5", a,
                                                            parameters={"Scene:name": "test"}))
    assert np.array_equal(snapshot.state.material, a.store_state().material)
    for _ in range(5):
        a.step()
    sa = a.store_state()
    a.close()
    other = two_gamma("energy", (1.4, 1.5))
    with pytest.raises(io.SnapshotError, match="materials .* are not this run's"):
        checkpoint.simulation_from_snapshot(snapshot, other)
    b = checkpoint.simulation_from_snapshot(snapshot)
    for _ in range(5):
        b.step()
    sb = b.store_state()
    b.close()
    for name in ("x", "v", "u", "h", "ids", "material"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name


def test_bad_material_input_is_refused_in_one_line(monkeypatch):
    state = random_state(1)
    bad = state.copy()
    bad.material[3] = 2
    with pytest.raises(ValueError, match=r"^material id 2 has no entry in the run's material table"):
        Simulation(bad, two_gamma("energy"))
    without = state.copy()
    without.material = None
    with pytest.raises(ValueError, match="carries no material ids"):
        Simulation(without, two_gamma("energy"))
    with pytest.raises(ValueError, match="unknown equation of state 'stiff'"):
        SimConfig(materials=({"kind": "stiff", "gamma": 1.4},))
    with pytest.raises(ValueError, match="gamma > 1"):
        SimConfig(materials=(AIR, {"kind": "ideal", "gamma": 0.9}))
    with pytest.raises(ValueError, match="material 0 has gamma = 1.4, not IdealGas"):
        SimConfig(gamma=1.4, materials=(HELIUM, AIR)).validate()
    monkeypatch.setattr(FORMULATIONS["standard"], "equations_of_state", ("stiffened",))
    with pytest.raises(ValueError, match="takes the equations of state stiffened, not material 0's 'ideal'"):
        two_gamma("standard").validate()


def contact_at_rest(n: int) -> ParticleState:
    """Air (gamma 1.4, rho 1) | a helium-like gas (gamma 5/3, rho 0.138) at P = 1 (equal pressure
    and temperature), each half of the periodic tube [0, 2) (tisph.ics.tube)."""
    from tisph.ics.tube import two_state_tube

    state = two_state_tube(n, rho_left=1.0, p_left=1.0, v_left=0.0, rho_right=0.138, p_right=1.0,
                           v_right=0.0, gamma=AIR.gamma, eta=1.2)
    state.material = (state.x[:, 0] >= 1.0).astype(np.int32)
    rho = np.where(state.material == 1, 0.138, 1.0)
    state.u = np.where(state.material == 1, HELIUM.internal_energy(rho, 1.0), AIR.internal_energy(rho, 1.0))
    return state


def test_two_gamma_contact_at_rest_keeps_its_pressure_with_the_energy_form():
    """n = 500 (69 helium particles per unit length), t = 0.1, H from phase weights, alpha = 1:
    max |P/P0 - 1| measured 0.0063 with the energy form and 0.250 with standard SPH."""
    errors = {}
    for formulation in ("standard", "energy"):
        config = two_gamma(formulation, alpha=1.0, h_from="phase")
        with Simulation(contact_at_rest(500), config) as sim:
            while sim.time < 0.1:
                sim.step(min(sim.timestep(), 0.1 - sim.time))
            errors[formulation] = float(np.abs(sim.derived()["P"] - 1.0).max())
            assert sim.conservation()["momentum"] < 1e-12
    assert errors["energy"] < 0.012
    assert errors["standard"] > 20 * errors["energy"]
