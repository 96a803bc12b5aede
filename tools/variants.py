"""Named variants: a formulation with parameter overrides, for the report, the stability suite
and the formulation table (``standard+cond``, ``energy-seed+hc``).

A variant name is accepted wherever those tools take a formulation; the scene and engine see the
base formulation and the overrides.  One declaration here; docs/energy-form.md explains them.
"""
from __future__ import annotations

from typing import Optional

VARIANTS = {
    "standard+cond": ("standard", {"sph.conductivity": 1.0},
                      "standard SPH with the Price (2008) artificial conductivity, alpha_u = 1"),
    "standard+vcond": ("standard", {"sph.conductivity": 0.1, "sph.conductivity_signal": "velocity"},
                       "standard SPH with the velocity-signal artificial conductivity, alpha_u = 0.1"),
    "energy+vcond": ("energy", {"sph.conductivity": 0.1, "sph.conductivity_signal": "velocity"},
                     "the energy form with the velocity-signal artificial conductivity, alpha_u = 0.1 "
                     "(sph.conductivity_signal = velocity: mixes u in shear layers)"),
    "energy-seed+hc": ("energy-seed", {"sph.h_continuous": True},
                       "the seed's equations with H continuous across contacts (sph.h_continuous)"),
    "energy+phase": ("energy", {"sph.h_from": "phase"},
                     "the energy form with H from the phase-weighted number density, continuous across "
                     "contacts (sph.h_from = phase)"),
    "energy+lagged": ("energy", {"sph.weight": "lagged", "sph.weight_alpha": 0.0},
                      "the energy form with the lagged volume weight x_j = V_j (sph.weight = lagged, "
                      "sph.weight_alpha = 0; docs/materials.md)"),
    "energy+continuity": ("energy", {"sph.weight": "continuity"},
                          "the energy form with a stiffened gas's volume from the continuity equation "
                          "(sph.weight = continuity; docs/materials.md): cases with a stiffened gas only"),
    "standard+phase": ("standard", {"sph.h_from": "phase"},
                       "standard SPH with H from the phase-weighted number density (sph.h_from = phase)"),
    "standard+linear": ("standard", {"sph.gradient": "linear", "sph.reconstruct": "none"},
                        "standard SPH with linearly exact (integral-approach) gradients in the forces"),
    "energy+linear": ("energy", {"sph.gradient": "linear", "sph.reconstruct": "none"},
                      "the energy form with linearly exact (integral-approach) gradients in the forces"),
    "standard+kernel": ("standard", {"sph.gradient": "kernel", "sph.reconstruct": "none"},
                        "standard SPH with the kernel's gradients in the forces"),
    "energy+kernel": ("energy", {"sph.gradient": "kernel", "sph.reconstruct": "none"},
                      "the energy form with the kernel's gradients in the forces"),
    "standard+kernel+rec": ("standard", {"sph.gradient": "kernel", "sph.reconstruct": "linear"},
                            "standard SPH with kernel gradients and viscosity on velocities reconstructed to "
                            "pair midpoints"),
    "energy+kernel+rec": ("energy", {"sph.gradient": "kernel", "sph.reconstruct": "linear"},
                          "the energy form with kernel gradients and viscosity on velocities reconstructed "
                          "to pair midpoints"),
    "standard+linear+rec": ("standard", {"sph.gradient": "linear", "sph.reconstruct": "linear"},
                            "standard SPH with linearly exact gradients and reconstructed viscosity"),
    "energy+linear+rec": ("energy", {"sph.gradient": "linear", "sph.reconstruct": "linear"},
                          "the energy form with linearly exact gradients and reconstructed viscosity")}


def names() -> list:
    """Every registered formulation, then every variant."""
    from tisph.numerics.formulations import FORMULATIONS

    return list(FORMULATIONS) + list(VARIANTS)


def base(name: str) -> str:
    """The formulation a variant (or plain formulation) runs, as summary.json names it."""
    return VARIANTS[name][0] if name in VARIANTS else name


def overrides(name: str) -> dict:
    """The variant's "sph.key" -> value overrides ({} for a plain formulation)."""
    return dict(VARIANTS[name][1]) if name in VARIANTS else {}


def cli_args(name: str) -> list:
    """``--formulation F [--set key=value ...]`` for a scene run of this variant."""
    from tisph.params import set_arguments

    return ["--formulation", base(name), *set_arguments(overrides(name))]


def config_overrides(name: str) -> dict:
    """The overrides as SimConfig keyword arguments (tisph.numerics.config: the field of each key)."""
    from tisph.numerics.config import PARAMETER_KEYS

    field_of = {key: field for field, key in PARAMETER_KEYS.items()}
    return {field_of[key]: value for key, value in overrides(name).items()}


def choose(text: Optional[str], allowed, what: str, default=None) -> list:
    """The names of a comma-separated ``--formulations``/``--cases`` list, each checked against
    ``allowed``; ``default`` (or every allowed name) when the list is empty."""
    if not text:
        return list(allowed if default is None else default)
    chosen = [t.strip() for t in text.split(",") if t.strip()]
    for name in chosen:
        if name not in allowed:
            raise ValueError(f"unknown {what} {name!r} (choose from {', '.join(allowed)})")
    return chosen
