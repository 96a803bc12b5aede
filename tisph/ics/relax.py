"""Relaxing an initial state at uniform pressure towards a formulation's own discrete equilibrium.

A sharp contact (a step in rho and u at equal P on equal-mass particles) is an exact solution
of the fluid equations but not of the discrete ones: every formulation's pressure estimate P_i
is off next to the step, and the particles move until their forces balance, with the pressure
error that balance leaves (docs/energy-form.md, section (c)).  Relaxation looks for a state
that is both at rest and at uniform SPH pressure: cycles of a few steps of the formulation's
own equations of motion from rest, after each of which the velocities are set to zero and
every u_i is scaled by (P0 / P_i)^(1/2) (a damped fixed-point iteration; its fixed points have
P_i = P0 and, being at rest after a free step, zero force up to the residual it reports).  What
this costs: u is no longer a step but changes over the few particles next to the contact, which
is what artificial conductivity does during a run (Price 2008, J. Comput. Phys. 227, 10040).
"""
from __future__ import annotations

import logging

import numpy as np

from tisph.numerics.state import ParticleState

log = logging.getLogger(__name__)


def relax_to_uniform_pressure(state: ParticleState, config, pressure: float, cycles: int = 600,
                              steps: int = 4) -> ParticleState:
    """The relaxed copy of ``state`` for the formulation of ``config`` (a SimConfig); see the
    module docstring.  Logs max |P/P0 - 1| before and after."""
    from tisph.numerics.integrator import InstabilityError
    from tisph.numerics.neighbours import GridError
    from tisph.numerics.simulation import Simulation

    if cycles < 0 or steps < 1:
        raise ValueError(f"relaxation needs cycles >= 0 and steps >= 1, got {cycles} and {steps}")
    current = state.copy()
    first = last = None
    for cycle in range(cycles + 1):
        with Simulation(current, config) as sim:
            try:
                sim.initialise()
                error = float(np.max(np.abs(sim.derived()["P"] / pressure - 1.0)))
                first = error if first is None else first
                last = error
                if cycle == cycles:
                    break
                for _ in range(steps):
                    sim.step()
            except (InstabilityError, GridError) as exc:
                raise ValueError(f"the relaxation to uniform pressure failed for {config.formulation!r} "
                                 f"at cycle {cycle} of {cycles}: {exc}") from None
            relaxed = sim.state()
            P = sim.derived()["P"]
        relaxed.v[:] = 0.0
        relaxed.u = relaxed.u * np.sqrt(pressure / P)
        relaxed.time = state.time
        current = relaxed
    log.info("relaxed to uniform pressure in %d cycles: max |P/P0 - 1| %.3g -> %.3g", cycles, first, last)
    return current


def energies_at_pressure(state: ParticleState, config, pressure: float) -> ParticleState:
    """A copy of ``state`` whose every u_i is its own material's u(rho_i, P0), rho_i the density
    of the formulation of ``config`` (a SimConfig) at the state's positions: P_i = P0 where the
    formulation measures it, without moving a particle.  One density pass; where a formulation's
    density depends on u (the energy form's default weight, (gamma_j - 1) m_j u_j) that is not
    its fixed point.  Logs max |P/P0 - 1| before and after."""
    from tisph.numerics.simulation import Simulation

    out = state.copy()
    errors = []
    for settled in (False, True):
        with Simulation(out, config) as sim:
            sim.initialise()
            derived, now = sim.derived(), sim.state()
        errors.append(float(np.max(np.abs(derived["P"] / pressure - 1.0))))
        if settled:
            break
        order = np.argsort(state.ids, kind="stable")  # the state's rows in id order
        material = np.zeros(state.n, np.int32) if now.material is None else now.material
        u = np.empty(state.n)
        for k, eos in enumerate(config.material_table):
            mine = material == k
            u[mine] = eos.internal_energy(derived["rho"][mine], pressure)
        out.u[order] = u
    log.info("u from the density of %s at P0: max |P/P0 - 1| %.3g -> %.3g", config.formulation, *errors)
    return out
