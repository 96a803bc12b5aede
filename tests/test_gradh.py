"""Grad-h formulations and conductivity: exact sums, brute-force forces, conservation, contacts."""
import math

import numpy as np
import pytest

from tisph.ics.lattice import cubic_lattice
from tisph.numerics.formulations import FORMULATIONS
from tisph.numerics.kernels import get_kernel
from tisph.numerics.simulation import SimConfig, Simulation
from tisph.numerics.state import ParticleState, support_radius
from tisph.scenes import contact
from tisph.scenes.runs import sim_config

GRADH = [name for name, cls in FORMULATIONS.items() if cls.uses_gradh]


def lattice_state(dim, per_side, eta=1.2, u=1.5):
    x = cubic_lattice([per_side] * dim, 0.0, 1.0)
    n = len(x)
    m = np.full(n, 1.0 / n)
    return ParticleState(x=x, v=np.zeros_like(x), m=m, u=np.full(n, u),
                         h=support_radius(np.full(n, 1.0 / n), eta, dim), box=np.ones(dim))


def disordered_state(dim, per_side, seed, amplitude=0.2, velocity=0.3):
    rng = np.random.default_rng(seed)
    state = lattice_state(dim, per_side)
    state.x = (state.x + amplitude / per_side * rng.uniform(-1, 1, state.x.shape)) % 1.0
    state.v = velocity * rng.standard_normal(state.x.shape)
    state.u = state.u * (1 + 0.3 * rng.uniform(-1, 1, state.n))
    state.m = state.m * (1 + 0.2 * rng.uniform(-1, 1, state.n))
    return state


def gradh_reference(formulation, state, gamma, kernel):
    """Brute-force numpy evaluation of the grad-h equations (module docstrings) at the state's H."""
    d = state.dim
    dx = state.x[:, None, :] - state.x[None, :, :]
    dx -= state.box * np.round(dx / state.box)
    r = np.sqrt((dx ** 2).sum(axis=2))
    H = state.h
    Hi, Hj = H[:, None], H[None, :]
    w_i = kernel.w_numpy(r, Hi)
    dwdr_i = kernel.dw_dr_numpy(r, Hi)
    dwdh_i = -(d * w_i + r * dwdr_i) / Hi
    safe = np.where(r > 0, r, 1.0)
    grad_i = np.where(r[..., None] > 0, (dwdr_i / safe)[..., None] * dx, 0.0)
    grad_j = np.where(r[..., None] > 0, (kernel.dw_dr_numpy(r, Hj) / safe)[..., None] * dx, 0.0)
    m, u, v = state.m, state.u, state.v
    vij = v[:, None, :] - v[None, :, :]
    out = {}
    if formulation == "standard-gradh":
        rho = (m * w_i).sum(axis=1)
        f = 1.0 / (1.0 + H / (d * rho) * (m * dwdh_i).sum(axis=1))
        P = (gamma - 1.0) * rho * u
        term = f * P / rho ** 2
        acc = -(m[None, :, None] * (term[:, None, None] * grad_i + term[None, :, None] * grad_j)).sum(axis=1)
        udot = term * (m[None, :] * (vij * grad_i).sum(axis=2)).sum(axis=1)
        out.update(rho=rho, gradh=f, P=P)
    else:
        n = w_i.sum(axis=1)
        q = (m * u * w_i).sum(axis=1)
        a = (H / (d * n) * (m * u * dwdh_i).sum(axis=1)
             / (1.0 + H / (d * n) * dwdh_i.sum(axis=1)))
        F = 1.0 - a[:, None] / (m * u)[None, :]
        coef = (gamma - 1.0) * (m * u)[None, :] * u[:, None]
        acc = -(coef[..., None] * ((F / q[:, None])[..., None] * grad_i
                                  + (F.T / q[None, :])[..., None] * grad_j)).sum(axis=1)
        udot = (coef * F / q[:, None] * (vij * grad_i).sum(axis=2)).sum(axis=1)
        out.update(rho=(m * w_i).sum(axis=1), q=q, gradh=a, P=(gamma - 1.0) * q)
    out.update(acc=acc, udot=udot)
    return out


def gradh_field(sim):
    a = sim.store.arrays(("gradh", "ids"))
    return a["gradh"][np.argsort(a["ids"], kind="stable")]


@pytest.mark.parametrize("formulation", GRADH)
@pytest.mark.parametrize("dim,per_side", [(1, 40), (2, 14), (3, 7)])
def test_uniform_lattice_sums_match_brute_force_and_forces_vanish(formulation, dim, per_side):
    state = lattice_state(dim, per_side)
    # the engines of tests/test_engine.py's lattice sums (viscous, the Balsara switch in 2D and 3D): at
    # rest the viscosity adds nothing, and the sums and H are those of an inviscid engine bit for bit
    sim = Simulation(state, SimConfig(formulation=formulation, kernel="wendland_c2", alpha=1.0,
                                      balsara=dim > 1, h_tol=1e-10))
    sim.initialise()
    solved = sim.state()
    d = sim.derived()
    ref = gradh_reference(formulation, solved, sim.config.gamma, get_kernel("wendland_c2", dim))
    np.testing.assert_allclose(d["rho"], ref["rho"], rtol=1e-12)
    np.testing.assert_allclose(gradh_field(sim), ref["gradh"], rtol=1e-10, atol=1e-14)
    if formulation == "energy":
        np.testing.assert_allclose(d["q"], ref["q"], rtol=1e-12)
    # H_i^d y_i = (2 eta)^d omega_i at the solved H (equal masses: rho / m is the number density)
    np.testing.assert_allclose(solved.h ** dim * d["rho"] / solved.m, (2 * 1.2) ** dim, rtol=1e-8)
    P = d["P"].mean()
    force_scale = P / (d["rho"].mean() * solved.h[0])
    assert np.abs(d["acc"]).max() < 1e-12 * force_scale
    assert np.abs(d["udot"]).max() < 1e-12 * force_scale * math.sqrt(P)


@pytest.mark.parametrize("formulation", GRADH)
def test_disordered_forces_match_brute_force(formulation):
    """Variable H (solved to 1e-10), unequal masses and energies: every term against numpy."""
    state = disordered_state(2, 10, seed=3)
    sim = Simulation(state, SimConfig(formulation=formulation, kernel="wendland_c2", alpha=0.0,
                                      h_tol=1e-10, h_max_iter=60))
    sim.initialise()
    solved = sim.state()
    d = sim.derived()
    ref = gradh_reference(formulation, solved, sim.config.gamma, get_kernel("wendland_c2", 2))
    assert np.ptp(solved.h) / solved.h.mean() > 0.05  # the supports really differ
    np.testing.assert_allclose(gradh_field(sim), ref["gradh"], rtol=1e-9,
                               atol=1e-12 * np.abs(ref["gradh"]).max())
    acc_scale = np.abs(ref["acc"]).max()
    np.testing.assert_allclose(d["acc"].reshape(ref["acc"].shape), ref["acc"], atol=1e-10 * acc_scale)
    np.testing.assert_allclose(d["udot"], ref["udot"], atol=1e-10 * np.abs(ref["udot"]).max())


def entropy(sim):
    """P / rho^gamma per particle, id order."""
    d = sim.derived()
    return (sim.config.gamma - 1.0) * sim.state().u / d["rho"] ** (sim.config.gamma - 1.0)


def inviscid_run(formulation, dt, steps):
    state = disordered_state(2, 12, seed=5, amplitude=0.1, velocity=0.1)
    sim = Simulation(state, SimConfig(formulation=formulation, kernel="wendland_c2", alpha=0.0,
                                      h_tol=1e-10, h_max_iter=60))
    sim.initialise()
    e0 = sim.totals()["energy"]
    a0 = entropy(sim)
    for _ in range(steps):
        sim.step(dt)
    return abs(sim.totals()["energy"] / e0 - 1.0), float(np.max(np.abs(entropy(sim) / a0 - 1.0)))


@pytest.fixture(scope="module")
def inviscid():
    """200 steps at dt = 2e-3 and at 1e-3 (as tests/test_engine.py); the symmetrised form coarse only."""
    runs = {f: (inviscid_run(f, 2e-3, 200), inviscid_run(f, 1e-3, 200)) for f in GRADH}
    runs["standard"] = (inviscid_run("standard", 2e-3, 200), None)
    return runs


@pytest.mark.parametrize("formulation", GRADH)
def test_energy_error_without_viscosity_is_small_and_second_order(formulation, inviscid):
    (e_coarse, _), (e_fine, _) = inviscid[formulation]
    assert e_coarse < 2e-5
    assert e_fine < e_coarse / 3.0  # second order would give 4


def test_standard_gradh_conserves_entropy_where_the_symmetrised_form_does_not(inviscid):
    """Without viscosity du/dt = (P/rho^2) drho/dt exactly, so P/rho^gamma is constant per
    particle up to the time-integration error; the symmetrised form's du/dt is not the
    derivative of its own density (measured: max |dA/A| = 1.1e-4 and 2.1e-5 against 0.069)."""
    (_, a_coarse), (_, a_fine) = inviscid["standard-gradh"]
    (_, a_standard), _ = inviscid["standard"]
    assert a_coarse < 3e-4
    assert a_fine < a_coarse / 3.0
    assert a_standard > 100 * a_coarse


def contact_run(formulation, t_end=0.3, **overrides):
    params = contact.SCENE.parameters()
    params.set("run.n", 100)
    for key, value in overrides.items():
        params.set(key, value)
    contact.SCENE.validate(params)
    sim = Simulation(contact.build(params), sim_config(contact.SCENE, params, formulation))
    sim.initialise()
    while sim.time < t_end - 1e-12:
        sim.step(min(sim.timestep(), t_end - sim.time))

    class _Run:
        pass

    run = _Run()
    run.sim = sim
    return contact.evaluate(run, params), sim


@pytest.fixture(scope="module")
def contacts():
    return {f: contact_run(f)[0]["max_dP"] for f in ["standard", "energy-seed"] + GRADH}


def test_grad_h_terms_do_not_remove_the_contact_blip(contacts):
    """1:4 contact, n = 100, t = 0.3 (measured: standard 0.54, energy-seed 0.115, standard-gradh
    0.49, energy 0.27).  Grad-h terms barely change standard SPH's blip; the gather density of
    the energy form undersamples the sparse side (a dense particle's own support, 2.4 of its
    spacings, is shorter than the 4 spacings between light particles), so its blip is over
    twice that of the seed's symmetrised form (docs/energy-form.md)."""
    assert 0.8 < contacts["standard-gradh"] / contacts["standard"] < 1.0
    assert contacts["energy"] > 2.0 * contacts["energy-seed"]
    assert contacts["energy"] < contacts["standard"] / 1.5


def test_conductivity_shrinks_the_blip_of_standard_sph_and_conserves_energy(contacts):
    errors, sim = contact_run("standard", **{"sph.conductivity": 1.0})
    assert errors["max_dP"] < contacts["standard"] / 3.0
    assert sim.conservation()["energy"] < 1e-5
    assert sim.conservation()["momentum"] < 1e-13


@pytest.mark.parametrize("gather,symmetrised", [("energy", "energy-seed"), ("standard-gradh", "standard")])
def test_at_constant_h_the_grad_h_forces_equal_the_symmetrised_ones(gather, symmetrised):
    """One H for every particle and f = 1: W(r, H_i) = Wbar_ij, so both give the same forces."""
    overrides = {"contact.constant_h": True}
    _, a = contact_run(gather, t_end=0.0, **overrides)
    _, b = contact_run(symmetrised, t_end=0.0, **overrides)
    acc_a, acc_b = a.derived()["acc"], b.derived()["acc"]
    np.testing.assert_allclose(acc_a, acc_b, atol=1e-12 * np.abs(acc_b).max())
    np.testing.assert_allclose(gradh_field(a), 1.0 if gather == "standard-gradh" else 0.0, atol=0)


def test_velocity_signal_conductivity_matches_brute_force_and_conserves_energy():
    """du_i/dt += sum_j m_j / rho_ij alpha_u |v_ij . x^_ij| (u_i - u_j) x^_ij . grad_i Wbar_ij
    (tisph.numerics.conductivity), the difference of two runs that differ only in the term."""
    state = disordered_state(2, 10, seed=3)
    base = dict(formulation="energy", kernel="wendland_c2", alpha=0.0, h_tol=1e-10, h_max_iter=60)
    plain = Simulation(state, SimConfig(**base))
    mixing = Simulation(state, SimConfig(**base, conductivity=0.7, conductivity_signal="velocity"))
    for sim in (plain, mixing):
        sim.initialise()
    solved, d = mixing.state(), mixing.derived()
    kernel = get_kernel("wendland_c2", 2)
    dx = solved.x[:, None, :] - solved.x[None, :, :]
    dx -= solved.box * np.round(dx / solved.box)
    r = np.sqrt((dx ** 2).sum(axis=2))
    safe = np.where(r > 0, r, 1.0)
    dwdr = 0.5 * (kernel.dw_dr_numpy(r, solved.h[:, None]) + kernel.dw_dr_numpy(r, solved.h[None, :]))
    vsig = np.abs(((solved.v[:, None, :] - solved.v[None, :, :]) * dx).sum(axis=2)) / safe
    rho_ij = 0.5 * (d["rho"][:, None] + d["rho"][None, :])
    du = solved.u[:, None] - solved.u[None, :]
    ref = np.where(r > 0, solved.m[None, :] / rho_ij * 0.7 * vsig * du * dwdr, 0.0).sum(axis=1)
    assert np.abs(ref).max() > 1e-3 * np.abs(d["udot"]).max()  # the term is really there
    term = d["udot"] - plain.derived()["udot"]
    np.testing.assert_allclose(term, ref, atol=1e-10 * np.abs(ref).max())
    assert abs(np.sum(solved.m * term)) < 1e-12 * np.sum(solved.m * np.abs(term))  # heat is only moved
    acc = plain.derived()["acc"]
    np.testing.assert_allclose(d["acc"], acc, atol=1e-12 * np.abs(acc).max())  # and no force


def test_negative_conductivity_is_rejected():
    with pytest.raises(ValueError, match="conductivity must be >= 0, got -1.0"):
        Simulation(lattice_state(1, 16), SimConfig(conductivity=-1.0))
