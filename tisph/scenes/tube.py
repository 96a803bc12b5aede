"""Pieces the 1D tube scenes (sod, contact and their two-gamma versions) share: the materials,
particle fields and the profile plot."""
from __future__ import annotations

from typing import Optional

import numpy as np

from tisph.numerics import eos
from tisph.scenes.profiles import plot_profiles


def tube_materials(params) -> Optional[tuple]:
    """The (left, right) equations of state of a tube of two materials (material 0, ``eos.*``, on
    the left, material 1, ``eos1.*``, on the right), or None for a tube of one gas (``eos.gamma``)."""
    return eos.material_table(params, 2) if "eos1.gamma" in params else None


def particle_fields(sim) -> tuple:
    """(x, fields) of a 1D run in id order: rho, P, v, u, q (energy form), H and, with several
    materials, the material ids and each particle's gamma."""
    state = sim.state()
    derived = sim.derived()
    fields = {"rho": derived["rho"], "P": derived["P"], "v": state.v[:, 0], "u": state.u,
              "volume": state.m / derived["rho"], "H": state.h}
    if "q" in derived:
        fields["q"] = derived["q"]
    if state.material is not None:
        table = sim.config.material_table
        fields["material"] = state.material
        fields["gamma"] = np.array([material.gamma for material in table])[state.material]
    return state.x[:, 0], fields


def write_profile_plot(ctx, reference_fn, title: str) -> None:
    """DIR/profile.png: every run's particle profiles against ``reference_fn(x) -> fields``.

    Skipped with ``--no-frames`` (run.frames = false), like every other picture a run draws.
    """
    if not ctx.params["run.frames"]:
        return
    runs = []
    for run in ctx.runs:
        x, fields = particle_fields(run.sim)
        runs.append((run.formulation, x, fields))
    x_ref = np.linspace(0.0, float(ctx.runs[0].sim.box[0]), 4001)
    plot_profiles(ctx.out / "profile.png", runs, (x_ref, reference_fn(x_ref, ctx.runs[0].sim.time)),
                  f"{title}, t = {ctx.runs[0].sim.time:.3g}")
