"""Equations of state, one small frozen declaration each, and the material table of a run.

A run has materials 0 .. N-1, each an equation of state with its parameters; every particle
carries its material id (the field ``material``, tisph.numerics.fields, allocated only when a run
has more than one).  Material 0 is the parameter section ``eos`` (``eos.gamma``, as every
single-material scene has it), material k > 0 the section ``eos<k>`` (``eos1.gamma``, ...):
:func:`material_parameters` declares them, :func:`material_table` builds the table from a
scene's parameters.

Each declaration evaluates itself in numpy (initial states, analysis) and gives the kernels its
row of the store's material table (:data:`TABLE_COLUMNS`; tisph.numerics.particles).  The ideal
gas, P = (gamma - 1) rho u and c = sqrt(gamma (gamma - 1) u), is Makino (2010, eq. 16 with
q = rho u) and docs/physics.md; how each formulation uses a per-particle gamma is
docs/physics.md, "Several materials".  The stiffened gas, P = (gamma - 1) rho u - gamma p_inf
(Harlow & Amsden 1971; Saurel & Abgrall 1999, eq. 2.1), is the ideal gas shifted by p_inf: a
liquid (water: gamma 4.4, p_inf 6e8 Pa) beside gases (docs/materials.md, "A liquid among gases").
Each declaration's own parameters (``gamma``; ``p_inf`` for the stiffened gas) are the scene
parameters of its section (:func:`material_parameters`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, Mapping

import numpy as np

from tisph.params import Param

#: The columns of the store's material table, one row per material; an equation of state fills
#: the columns it knows and leaves the others 0 (an ideal gas has p_inf = 0).
TABLE_COLUMNS = ("gamma_minus_1", "gamma_gamma_minus_1", "gamma", "p_inf", "gamma_p_inf")
#: The most materials a run may declare (the rows of the store's table).
MAX_MATERIALS = 8


@dataclass(frozen=True)
class IdealGas:
    """The ideal gas of adiabatic index ``gamma`` > 1: P = (gamma - 1) rho u."""

    gamma: float
    kind: str = field(default="ideal", init=False)

    def __post_init__(self):
        object.__setattr__(self, "gamma", float(self.gamma))
        if not self.gamma > 1.0:
            raise ValueError(f"the ideal gas needs gamma > 1, got {self.gamma}")

    def pressure(self, rho, u):
        return (self.gamma - 1.0) * np.asarray(rho, dtype=np.float64) * np.asarray(u, dtype=np.float64)

    def sound_speed(self, rho, u):
        return np.sqrt(self.gamma * (self.gamma - 1.0) * np.maximum(np.asarray(u, dtype=np.float64), 0.0))

    def internal_energy(self, rho, P):
        """u of the density ``rho`` and pressure ``P``."""
        return np.asarray(P, dtype=np.float64) / ((self.gamma - 1.0) * np.asarray(rho, dtype=np.float64))

    def table_row(self) -> Dict[str, float]:
        """This material's entries of the store's table (:data:`TABLE_COLUMNS`)."""
        return {"gamma_minus_1": self.gamma - 1.0, "gamma_gamma_minus_1": self.gamma * (self.gamma - 1.0),
                "gamma": self.gamma}

    def record(self) -> Dict[str, Any]:
        """The declaration as a JSON-able dict (checkpoints; :func:`equation_of_state` reads it back)."""
        return asdict(self)


    @staticmethod
    def parameters(k: int, default: "IdealGas") -> Dict[str, Param]:
        """The scene parameters of material ``k`` beyond ``eos.gamma`` (material 0's, every scene's)."""
        if k == 0:
            return {}
        return {f"{section(k)}.gamma": Param(default.gamma, f"adiabatic index of material {k}, an ideal gas",
                                             above=1.0)}

    @classmethod
    def from_parameters(cls, params: Mapping[str, Any], k: int) -> "IdealGas":
        return cls(params[f"{section(k)}.gamma"])


@dataclass(frozen=True)
class StiffenedGas:
    """The stiffened gas P = (gamma - 1) rho u - gamma p_inf (Harlow & Amsden 1971; Saurel &
    Abgrall 1999, eq. 2.1), c^2 = gamma (P + p_inf) / rho: a liquid's equation of state, water with
    gamma 4.4 and p_inf 6e8 Pa; p_inf = 0 is the ideal gas."""

    gamma: float
    p_inf: float
    kind: str = field(default="stiffened", init=False)

    def __post_init__(self):
        object.__setattr__(self, "gamma", float(self.gamma))
        object.__setattr__(self, "p_inf", float(self.p_inf))
        if not self.gamma > 1.0:
            raise ValueError(f"the stiffened gas needs gamma > 1, got {self.gamma}")
        if not (math.isfinite(self.p_inf) and self.p_inf >= 0.0):
            raise ValueError(f"the stiffened gas needs a finite p_inf >= 0, got {self.p_inf}")

    def pressure(self, rho, u):
        rho, u = np.asarray(rho, dtype=np.float64), np.asarray(u, dtype=np.float64)
        return (self.gamma - 1.0) * rho * u - self.gamma * self.p_inf

    def sound_speed(self, rho, u):
        c2 = self.gamma * (self.pressure(rho, u) + self.p_inf) / np.asarray(rho, dtype=np.float64)
        return np.sqrt(np.maximum(c2, 0.0))

    def internal_energy(self, rho, P):
        """u of the density ``rho`` and pressure ``P``: (P + gamma p_inf) / ((gamma - 1) rho)."""
        P = np.asarray(P, dtype=np.float64)
        return (P + self.gamma * self.p_inf) / ((self.gamma - 1.0) * np.asarray(rho, dtype=np.float64))

    def table_row(self) -> Dict[str, float]:
        g = self.gamma
        return {"gamma_minus_1": g - 1.0, "gamma_gamma_minus_1": g * (g - 1.0), "gamma": g,
                "p_inf": self.p_inf, "gamma_p_inf": g * self.p_inf}

    def record(self) -> Dict[str, Any]:
        return asdict(self)

    @staticmethod
    def parameters(k: int, default: "StiffenedGas") -> Dict[str, Param]:
        out = {} if k == 0 else {
            f"{section(k)}.gamma": Param(default.gamma, f"adiabatic index of material {k}, a stiffened "
                                         f"gas P = (gamma - 1) rho u - gamma p_inf", above=1.0)}
        out[f"{section(k)}.p_inf"] = Param(default.p_inf, f"p_inf of material {k}, a stiffened gas "
                                           f"(the pressure scale of its stiffness)", at_least=0.0)
        return out

    @classmethod
    def from_parameters(cls, params: Mapping[str, Any], k: int) -> "StiffenedGas":
        return cls(params[f"{section(k)}.gamma"], params[f"{section(k)}.p_inf"])


#: The equations of state by name.
EQUATIONS_OF_STATE = {"ideal": IdealGas, "stiffened": StiffenedGas}


def equation_of_state(kind: str, **parameters):
    """The equation of state ``kind`` with ``parameters``; ValueError in one line when unknown."""
    if kind not in EQUATIONS_OF_STATE:
        raise ValueError(f"unknown equation of state {kind!r} (choose from {', '.join(EQUATIONS_OF_STATE)})")
    return EQUATIONS_OF_STATE[kind](**parameters)


def as_material(value):
    """A declaration, or one from its :meth:`IdealGas.record` (a checkpoint's JSON)."""
    if isinstance(value, Mapping):
        record = dict(value)
        return equation_of_state(record.pop("kind", "ideal"), **record)
    if not isinstance(value, tuple(EQUATIONS_OF_STATE.values())):
        raise ValueError(f"a material must be an equation of state, got {value!r}")
    return value


def section(k: int) -> str:
    """The parameter section of material ``k``: ``eos``, ``eos1``, ``eos2``, ..."""
    return "eos" if k == 0 else f"eos{k}"


def material_parameters(materials) -> Dict[str, Param]:
    """The scene parameters of a scene's ``materials`` (its declarations, their defaults): each
    one's own (``eos1.gamma``, ``eos1.p_inf``, ...; material 0's ``eos.gamma`` is every scene's,
    tisph.numerics.config)."""
    if not 1 <= len(materials) <= MAX_MATERIALS:
        raise ValueError(f"a run has 1 to {MAX_MATERIALS} materials, got {len(materials)}")
    out = {}
    for k, material in enumerate(materials):
        out.update(material.parameters(k, material))
    return out


def material_table(params: Mapping[str, Any], n: int) -> tuple:
    """The equations of state of materials 0 .. n-1 from a scene's parameters: a stiffened gas
    where the material's section declares a ``p_inf`` > 0 (:func:`material_parameters` declares it
    for the scene's stiffened gases), an ideal gas otherwise (``eos.gamma``, ``eos1.gamma``, ...;
    a stiffened gas of p_inf = 0 is the ideal gas)."""
    def stiffened(k):
        key = f"{section(k)}.p_inf"
        return key in params and params[key] > 0.0

    return tuple((StiffenedGas if stiffened(k) else IdealGas).from_parameters(params, k) for k in range(n))


def stiff(materials) -> bool:
    """Whether any of ``materials`` has a stiffness p_inf > 0 (the kernels then compile it in)."""
    return any(material.table_row().get("p_inf", 0.0) > 0.0 for material in materials)


def table_array(materials) -> np.ndarray:
    """The store's material table: one row per material, the columns of :data:`TABLE_COLUMNS`."""
    if not 1 <= len(materials) <= MAX_MATERIALS:
        raise ValueError(f"a run has 1 to {MAX_MATERIALS} materials, got {len(materials)}")
    table = np.zeros((MAX_MATERIALS, len(TABLE_COLUMNS)))
    for k, eos in enumerate(materials):
        row = eos.table_row()
        table[k] = [row.get(name, 0.0) for name in TABLE_COLUMNS]
    return table


def per_particle(materials, material, name: str, n: int) -> np.ndarray:
    """The table column ``name`` of each particle's material (``material`` None: material 0)."""
    values = np.array([eos.table_row()[name] for eos in materials])
    return np.full(n, values[0]) if material is None else values[np.asarray(material)]
