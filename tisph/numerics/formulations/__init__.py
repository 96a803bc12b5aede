"""SPH formulations, one module each, sharing the hook interface of :mod:`.base`."""
from __future__ import annotations

from tisph.numerics.formulations.energy import EnergySPH
from tisph.numerics.formulations.energy_seed import EnergySeedSPH
from tisph.numerics.formulations.standard import StandardSPH
from tisph.numerics.formulations.standard_gradh import StandardGradhSPH

FORMULATIONS = {"standard": StandardSPH, "energy": EnergySPH,
                "standard-gradh": StandardGradhSPH, "energy-seed": EnergySeedSPH}
"""The registry: one line per formulation (its module declares everything else about it)."""

COMPARE = ("standard", "energy")
"""What ``--compare`` runs side by side: standard SPH and the energy form that works at contacts."""

LEGACY_NAMES = {"energy": "energy-seed", "energy-gradh": "energy"}
"""What a formulation name written by tisph 0.1 (snapshots, config files) is called now: 0.1
called the seed's symmetrised equations "energy" and the pressure-energy scheme "energy-gradh"."""


def formulation_class(name: str):
    """The formulation class registered as ``name``; ValueError naming it when unknown."""
    try:
        return FORMULATIONS[name]
    except KeyError:
        if name in LEGACY_NAMES:  # only names no longer registered reach here
            raise ValueError(f"formulation {name!r} is now called {LEGACY_NAMES[name]!r} "
                             "(the seed's symmetrised equations are 'energy-seed')") from None
        raise ValueError(f"unknown formulation {name!r} (choose from {', '.join(FORMULATIONS)})") from None
