"""The per-particle fields, declared once, as SWIFT's per-scheme output lists declare theirs: what
the particle store allocates and when, what the neighbour grid's sort carries with its particle,
what snapshots write under which SWIFT name and restarts read back.  The store, the grid's carried
list, the restart fields and the snapshot and checkpoint writers are derived from
:data:`PARTICLE_FIELDS`; a formulation declares its own fields with the same record
(tisph.numerics.formulations.base).  Units are SWIFT's base-unit exponents (mass, length, time,
current, temperature; tisph's code units are dimensionless), the a-scale exponents (of the scale
factor between co-moving and physical values) those of SWIFT's pressure-energy scheme.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Tuple, Union

NONE, LENGTH, SPEED, ACCELERATION = (0, 0, 0, 0, 0), (0, 1, 0, 0, 0), (0, 1, -1, 0, 0), (0, 1, -2, 0, 0)
RATE, MASS, DENSITY, PRESSURE = (0, 0, -1, 0, 0), (1, 0, 0, 0, 0), (1, -3, 0, 0, 0), (1, -1, -2, 0, 0)
SPECIFIC_ENERGY, ENERGY_RATE, VOLUME = (0, 2, -2, 0, 0), (0, 2, -3, 0, 0), (0, 3, 0, 0, 0)


def energy_a_scale(gamma: float) -> float:  # a specific energy's and its rate's
    return -3.0 * (gamma - 1.0)


def pressure_a_scale(gamma: float) -> float:  # a pressure's or an energy density's
    return -3.0 * gamma


def sound_speed_a_scale(gamma: float) -> float:
    return -1.5 * (gamma - 1.0)


#: The groups the grid's sort carries, in its order: vectors, scalars that outlive a step, ids.
CARRY_GROUPS = ("kinematic", "persistent", "ids")
#: The store options a field's allocation can depend on ("always": every store).
ALLOCATIONS = ("always", "curl", "alpha", "phase", "correction", "reconstruct", "materials", "weight",
               "continuity")


@dataclass(frozen=True)
class ParticleField:
    """One per-particle field.  ``role`` says what snapshots write and restarts read back: "state"
    (written from the host state, :class:`tisph.numerics.state.ParticleState`, which loading
    restores), "derived" (written from the store, restored by a restart) or None (neither)."""

    name: str  # the store's attribute (the state fields': ParticleState's too)
    description: str  # the snapshot dataset's Description
    dataset: Optional[str] = None  # its SWIFT name in snapshots (None: never written)
    unit: Tuple[float, ...] = NONE  # base-unit exponents
    a_scale: Union[float, Callable[[float], float]] = 0.0  # a-scale exponent, or a function of gamma
    dtype: str = "real"  # "real" (the run's precision), "i8", "i32" or "i64"
    shape: str = "scalar"  # or "vector" (d components) or "matrix" (d x d, row-major)
    when: str = "always"  # the store option that allocates it (ALLOCATIONS)
    carry: Optional[str] = None  # the group of CARRY_GROUPS the sort moves it in (None: recomputed)
    role: Optional[str] = None
    initial: Union[None, float, str] = None  # what loading sets it to: a number or a state field's name
    comoving: bool = True  # False for counts and weights (SWIFT's "stored as physical")
    dataset_dtype: Optional[str] = None  # the snapshot's numpy type where it is not the store's

    def __post_init__(self):
        if self.when not in ALLOCATIONS or self.carry not in CARRY_GROUPS + (None,):
            raise ValueError(f"field {self.name!r}: allocation {self.when!r} or carry {self.carry!r} unknown")
        if self.role not in ("state", "derived", None) or (self.role and not self.dataset):
            raise ValueError(f"field {self.name!r}: role {self.role!r} needs a dataset name")

    def width(self, dim: int) -> int:
        """Components per particle in ``dim`` dimensions (0: a scalar field)."""
        return {"scalar": 0, "vector": dim, "matrix": dim * dim}[self.shape]

    def a_exponent(self, gamma: float) -> float:
        return float(self.a_scale(gamma) if callable(self.a_scale) else self.a_scale)


F = ParticleField
#: Every store's fields and the optional ones, in allocation order (the order, too, in which the
#: sort carries each group); the datasets' names, units and a-scale exponents as SWIFT's
#: pressure-energy scheme writes them, tisph's own fields after them.
PARTICLE_FIELDS = (
    F("x", "Co-moving positions of the particles", "Coordinates", LENGTH, 1.0, shape="vector",
      carry="kinematic", role="state"),
    F("v", "Peculiar velocities of the particles", "Velocities", SPEED, shape="vector", carry="kinematic",
      role="state"),
    F("vp", "Velocities predicted to the current time", shape="vector", carry="kinematic", initial="v"),
    F("acc", "Accelerations of the particles", "Accelerations", ACCELERATION, 1.0, shape="vector",
      role="derived", initial=0.0),
    F("u", "Co-moving thermal energies per unit mass of the particles", "InternalEnergies", SPECIFIC_ENERGY,
      energy_a_scale, carry="persistent", role="state"),
    F("up", "Thermal energies per unit mass predicted to the current time", carry="persistent", initial="u"),
    F("udot", "Time derivatives of the thermal energies per unit mass of the particles",
      "InternalEnergyRates", ENERGY_RATE, energy_a_scale, role="derived", initial=0.0),
    F("m", "Masses of the particles", "Masses", MASS, carry="persistent", role="state"),
    F("h", "Kernel support radii H of the particles (the kernel vanishes for r >= H); "
      "SmoothingLengths = H / gamma_K", "KernelSupportRadii", LENGTH, 1.0, carry="persistent", role="state"),
    F("rho", "Co-moving mass densities of the particles", "Densities", DENSITY, -3.0, role="derived"),
    F("P", "Co-moving smoothed pressures of the particles", "Pressures", PRESSURE, pressure_a_scale,
      role="derived"),
    F("divv", "Local velocity divergences of the particles", "VelocityDivergences", RATE, role="derived",
      initial=0.0),
    F("vsig", "Signal velocities of the particles (the time step's)"),
    F("cs", "Sound speeds of the particles", "SoundSpeeds", SPEED, sound_speed_a_scale),
    F("ngb", "Neighbours inside the kernel support (self included)", "NeighbourCounts", dtype="i32",
      role="derived", comoving=False),
    F("ids", "Unique IDs of the particles", "ParticleIDs", dtype="i64", carry="ids", role="state",
      comoving=False, dataset_dtype="uint64"),
    F("material", "Material ids of the particles: their rows of the run's material table (equation of "
      "state and its parameters, tisph.numerics.eos; runs of more than one material)", "MaterialIDs",
      dtype="i32", when="materials", carry="persistent", role="state", comoving=False),
    F("volume", "Volumes V_i of the particles from their last density pass, from which the next pass's "
      "volume weights are taken: x_i / y_i (sph.weight = lagged) or the volume of the particle's "
      "material at the smoothed pressure (sph.weight = pressure), or with sph.weight = continuity a "
      "stiffened gas's volume integrated in time, a gas's x_i / y_i (docs/materials.md)", "Volumes",
      VOLUME, 3.0, when="weight", carry="persistent", role="state"),
    F("rho_rate", "Rates d ln rho / dt of the stiffened-gas particles' densities from the continuity "
      "equation that keeps them on their isentropes (sph.weight = continuity, docs/materials.md; 0 for "
      "gases)", "LogDensityRates", RATE, carry="persistent", role="derived", initial=0.0, when="continuity"),
    F("scratch", "Scratch of the smoothing-length iteration"),
    F("h_next", "The last Newton proposals for the kernel support radii H (the next step starts its "
      "smoothing-length iteration from them)", "KernelSupportProposals", LENGTH, 1.0, role="derived",
      initial="h"),
    F("h_prev", "The previous step's Newton proposals for the kernel support radii (with "
      "KernelSupportProposals, the history from which the next step's first guess is extrapolated; "
      "0 where there is none)", "PreviousKernelSupportProposals", LENGTH, 1.0, carry="persistent",
      role="derived", initial=0.0),
    F("curl", "Moduli of the velocity curl (Balsara 1995 switch)", when="curl"),
    F("balsara", "Balsara (1995) factors of the particles", when="curl"),
    F("alpha", "Artificial viscosity parameters alpha_i of the particles (Morris & Monaghan 1997 "
      "time-dependent switch)", "ViscosityParameters", when="alpha", carry="persistent", role="derived",
      comoving=False),
    F("kappa", "Phase weights kappa_i of the particles: each counts 1 / kappa_i in the number density "
      "that sets H (sph.h_from = phase, docs/energy-form.md)", "PhaseWeights", when="phase",
      carry="persistent", role="derived", initial=1.0, comoving=False),
    F("corr", "Correction matrices C_i of the integral-approach gradients", shape="matrix",
      when="correction"),
    F("corr_ok", "Whether C_i could be inverted", dtype="i8", when="correction"),
    F("gradv", "Velocity gradients of the reconstruction", shape="matrix", when="reconstruct"),
    F("gradu", "Energy gradients of the reconstruction", shape="vector", when="reconstruct"),
    F("shock", "Shock indicators of the reconstruction", when="reconstruct"),
    F("shock_near", "The largest shock indicator within each support", when="reconstruct"),
)

#: SWIFT's smoothing length h = H / gamma_K (Dehnen & Aly 2012), a second dataset of the field h
#: that the snapshot writer converts (tisph.output.io); not a store field of its own.
SMOOTHING_LENGTHS = F(
    "h", "Co-moving smoothing lengths h of the particles in SWIFT's convention: kernel support "
    "H = gamma_K h, h twice the kernel standard deviation (Dehnen & Aly 2012)", "SmoothingLengths",
    LENGTH, 1.0, role="state")
del F


def declared_field(name: str) -> ParticleField:
    """The declared field ``name``."""
    return next(f for f in PARTICLE_FIELDS if f.name == name)


def dataset_field(dataset: str) -> Optional[ParticleField]:
    """The declared field a snapshot writes as ``dataset`` (None: none is declared so)."""
    return next((f for f in PARTICLE_FIELDS + (SMOOTHING_LENGTHS,) if f.dataset == dataset), None)


def state_fields() -> tuple:
    """The fields snapshots write from the host state (SmoothingLengths beside H); those not
    allocated in every store (the material ids) are written where the state holds them."""
    return tuple(f for f in PARTICLE_FIELDS if f.role == "state") + (SMOOTHING_LENGTHS,)
