"""The engine configuration of one run, :class:`SimConfig`: each field declared once, with its
default, meaning and range (a :class:`tisph.params.Param`), from which the scenes' ``sph.*`` and
``eos.*`` parameters (:data:`PARAMETERS`) and the checks of both are made."""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Mapping

from tisph.numerics.conductivity import CONDUCTIVITY_SIGNALS
from tisph.numerics.eos import MAX_MATERIALS, IdealGas, as_material
from tisph.numerics.eos import stiff as eos_stiff
from tisph.numerics.formulations import FORMULATIONS, formulation_class
from tisph.numerics.kernels import KERNEL_NAMES, get_kernel
from tisph.params import Param

H_FROM = ("formulation", "number", "phase")
"""What the smoothing length follows: the formulation's own volume element (m/rho, U/q), the
number density n_i = sum_j Wbar_ij (symmetrised formulations), or the number density in which
each particle counts 1 / kappa_j, its phase weight (tisph.numerics.phase; energy and the symmetrised
formulations)."""
GRADIENTS = ("kernel", "linear")
RECONSTRUCTIONS = ("none", "linear")
WEIGHTS = ("auto", "energy", "lagged", "pressure", "continuity")
FORCE_PASSES = ("auto", "gather", "symmetric")
SYMMETRIC_FROM = 16384
"""Particles from which ``sph.force_pass = auto`` takes the symmetric passes
(tisph.numerics.engine.symmetric_or_gather).  Measured on 2 cores (docs/performance.md): from 28k
particles a KH step costs 0.72 - 0.84 of the gather's; at 7k the symmetric step ranged from 0.72
to 1.24 of it over four sittings, its colours' parallel loops too short for Taichi's thread pool
to wake its threads reliably.  A particle count, not the thread count, decides, so a run compiles
the same code on any number of threads."""


def _declared(default, help: str, section: str = "sph", **declaration):
    """A SimConfig field that is the scene parameter ``<section>.<field name>``."""
    return field(default=default, metadata={"section": section, "param": Param(default, help, **declaration)})


@dataclass
class SimConfig:
    """Physical and numerical parameters of one run.  A declared field is the scene parameter
    ``sph.<name>`` (``eos.gamma``); the others (u_floor, dt_collapse, h_fail_steps, materials) are
    the engine's.  ``materials`` is the material table a scene with several materials supplies
    (tisph.numerics.eos: material 0 is the ideal gas of ``gamma``); empty, the run has the one
    ideal gas of ``gamma``."""

    formulation: str = _declared("energy", "SPH formulation: " + ", ".join(FORMULATIONS)
                                 + " (docs/energy-form.md)")
    kernel: str = _declared("cubic", "smoothing kernel: " + ", ".join(KERNEL_NAMES))
    gamma: float = _declared(5.0 / 3.0, "adiabatic index of the ideal gas, P = (gamma - 1) rho u",
                             section="eos", above=1.0)
    eta: float = _declared(1.2, "support radius H = 2 eta V^(1/d), V the particle volume "
                                "(neighbours ~ (2 eta)^d)", above=0.0)
    cfl: float = _declared(0.3, "Courant factor of dt = cfl h / v_sig", above=0.0, at_most=1.0)
    acc_cfl: float = _declared(0.3, "acceleration factor of dt = acc_cfl sqrt(h / |a|)", above=0.0)
    alpha: float = _declared(1.0, "artificial viscosity alpha (Monaghan 1997), the ceiling with the switch",
                             at_least=0.0)
    beta: float = _declared(3.0, "signal-velocity beta of the viscosity and the time step", at_least=0.0)
    balsara: bool = _declared(False, "Balsara (1995) shear switch on the viscosity (2D and 3D)")
    h_tol: float = _declared(1e-3, "smoothing-length iteration tolerance max |H_new / H - 1|", above=0.0)
    h_max_iter: int = _declared(30, "density passes per step before the h iteration counts as unconverged",
                                at_least=1)
    h_iterate_all: bool = _declared(False, "every h pass sums all particles, not only those whose H moved")
    fixed_h: bool = _declared(False, "keep every support radius at its initial value")
    u_floor: float = -1.0  # < 0: 1e-10 of the smallest initial u
    guard: bool = _declared(True, "energy guards: a half kick lowers u by at most 1/sqrt(2), u above a floor")
    cell_fraction: float = _declared(1.0, "neighbour-grid cell width over the median support radius",
                                     above=0.0)
    dt_collapse: float = 1e-6  # stop when dt < dt_collapse x the first step's dt
    h_fail_steps: int = 10  # stop after this many consecutive steps with unconverged h
    conductivity: float = _declared(0.0, "artificial conductivity alpha_u (Price 2008); 0 = off",
                                    at_least=0.0)
    conductivity_signal: str = _declared(
        "pressure", "the conductivity's signal speed: pressure, sqrt(|P_i - P_j| / rho_ij) (Price 2008), "
        "or velocity, |v_ij . x_ij| / r_ij (Wadsley et al. 2008), which mixes u in shear layers "
        "(docs/physics.md)", choices=CONDUCTIVITY_SIGNALS)
    alpha_switch: bool = _declared(False, "Morris & Monaghan (1997) per-particle alpha_i in "
                                          "[alpha_min, alpha]")
    alpha_min: float = _declared(0.1, "floor of the switch's alpha_i (at most sph.alpha)", at_least=0.0)
    alpha_decay: float = _declared(0.1, "the switch's decay: alpha_i relaxes over h / (alpha_decay c)",
                                   above=0.0)
    h_continuous: bool = _declared(False, "symmetrised formulations: H_i >= H_j - r_ij for every neighbour")
    h_from: str = _declared(
        "formulation", "what H follows: the formulation's volume (formulation), the number density "
        "(number; symmetrised formulations) or the number density with phase weights, continuous "
        "across contacts (phase; the symmetrised formulations and energy; docs/energy-form.md)",
        choices=H_FROM)
    h_phase_max: float = _declared(
        100.0, "with h_from = phase: the largest phase weight kappa_i (a particle counts 1 / kappa_i in "
        "the number density that sets H, so a dense phase has up to kappa_i times the neighbours)",
        at_least=1.0)
    gradient: str = _declared(
        "kernel", "gradient in the forces, viscosity and conductivity: kernel, or linear (integral "
        "approach, Garcia-Senz et al. 2012: its difference-form estimate is exact for linear fields; "
        "docs/physics.md)", choices=GRADIENTS)
    gradient_condition: float = _declared(
        1e4, "with gradient = linear: a correction matrix with a larger condition number falls back "
        "to the kernel gradient (counted in guards)", at_least=1.0)
    reconstruct: str = _declared(
        "none", "viscosity and conductivity on values reconstructed linearly to each pair's midpoint "
        "with a van Leer limiter (none, linear; docs/physics.md)", choices=RECONSTRUCTIONS)
    reconstruct_shock: float = _declared(
        0.01, "with reconstruct = linear: the reconstruction fades out, and the plain viscosity acts, "
        "where a particle within a pair's supports compresses faster than this (-div v H / c, weighted "
        "by the compression's share of grad v; gone at twice it): shocks (docs/physics.md)", above=0.0)
    weight: str = _declared(
        "auto", "the energy form's volume weight x_j, y_i = sum_j x_j W_ij and V_i = x_i / y_i: auto, "
        "pressure where a material is a stiffened gas, else energy; energy, "
        "(gamma_j - 1) m_j u_j (Makino 2010); lagged, P_j^alpha V_j with P_j and V_j = x_j / y_j from "
        "the previous step (P_i then from the equation of state at m_i / V_i); pressure, P_j V_j "
        "with V_j j's volume at the last pass's smoothed pressure (P_i = y_i); or continuity, a "
        "stiffened gas's V_j integrated by the continuity equation, x_j = P_j V_j, its P_i from its "
        "equation of state, the gases' P_i = y_i (docs/materials.md)", choices=WEIGHTS)
    weight_alpha: float = _declared(
        1.0, "with weight = lagged: the exponent alpha of x_j = P_j^alpha V_j (1: the pressure, 0: the "
        "volume alone)", at_least=0.0, at_most=1.0)
    weight_iterations: int = _declared(
        0, "with weight = pressure: further density passes per step, each from the volumes of the last, "
        "towards the fixed point y_i = sum_j P_j V_j(P_j) W_ij (docs/materials.md)", at_least=0)
    force_pass: str = _declared(
        "auto", "the force pass and the reconstruction's matrices and slopes: gather (each particle "
        "sums its pairs, every pair visited from both sides), symmetric (each pair once, its terms "
        f"added to both particles in the fixed order of a block colouring) or auto, symmetric from "
        f"{SYMMETRIC_FROM:,} particles (docs/performance.md)", choices=FORCE_PASSES)
    materials: tuple = ()  # the equations of state of materials 0 .. N-1 (tisph.numerics.eos)

    def __post_init__(self):
        self.materials = tuple(as_material(m) for m in self.materials)

    @property
    def material_table(self) -> tuple:
        """The run's equations of state, material 0 first (one ideal gas of gamma by default)."""
        return self.materials or (IdealGas(self.gamma),)

    @property
    def multi_material(self) -> bool:
        """Whether the particles carry material ids (more than one material)."""
        return len(self.materials) > 1

    @property
    def stiff(self) -> bool:
        """Whether a material has a stiffness p_inf > 0 (a stiffened gas, compiled into the kernels)."""
        return self.multi_material and eos_stiff(self.materials)

    @property
    def volume_weight(self) -> str:
        """The energy form's weight this run takes (``weight`` with auto resolved): pressure for the
        energy form with a stiffened gas, else the seed's energy; the other formulations' is energy."""
        if self.weight != "auto":
            return self.weight
        return "pressure" if self.stiff and self.formulation == "energy" else "energy"

    @property
    def uses_correction(self) -> bool:
        """Whether the run needs the integral approach's correction matrices (either option)."""
        return self.gradient == "linear" or self.reconstruct == "linear"

    @classmethod
    def from_parameters(cls, params: Mapping[str, Any], **fixed) -> "SimConfig":
        """The configuration of a scene's parameters (every declared field from its key, then ``fixed``)."""
        values = {name: params[key] for name, key in PARAMETER_KEYS.items()}
        values.update(fixed)
        return cls(**values)

    def validate(self, keys: bool = False) -> None:
        """ValueError naming the first value outside its declaration or a combination the engine
        refuses; ``keys``: name the values as the scene parameters (sph.h_from), not the fields."""
        name = PARAMETER_KEYS.__getitem__ if keys else str
        form_cls = formulation_class(self.formulation)  # naming an unknown or renamed one
        get_kernel(self.kernel, 1)
        for field_name, declared in DECLARED.items():
            message = declared.violation(name(field_name), getattr(self, field_name))
            if message:
                raise ValueError(message)
        symmetrised = "the symmetrised formulations (standard, energy-seed)"
        if self.h_continuous and form_cls.uses_gradh:
            raise ValueError(f"{name('h_continuous')} applies to {symmetrised}, not {self.formulation!r}")
        if not form_cls.accepts_h_from(self.h_from):
            also = " and energy" if self.h_from == "phase" else ""
            raise ValueError(f"{name('h_from')} {self.h_from!r} applies to {symmetrised}{also}, "
                             f"not {self.formulation!r}")
        if self.h_from == "phase" and self.fixed_h:
            raise ValueError(f"{name('h_from')} 'phase' and {name('fixed_h')} exclude each other")
        if self.h_continuous and self.fixed_h:
            raise ValueError(f"{name('h_continuous')} and {name('fixed_h')} exclude each other")
        if len(self.materials) > MAX_MATERIALS:
            raise ValueError(f"a run has at most {MAX_MATERIALS} materials, got {len(self.materials)}")
        if self.materials and self.materials[0].gamma != self.gamma:
            raise ValueError(f"material 0 has {name('gamma')} = {self.gamma}, not {self.materials[0]}")
        if self.weight not in ("auto", "energy") and self.formulation != "energy":
            raise ValueError(f"{name('weight')} {self.weight!r} is the energy form's, "
                             f"not {self.formulation!r}'s")
        if self.weight == "continuity" and not self.stiff:
            raise ValueError(f"{name('weight')} 'continuity' integrates the volumes of stiffened gases, "
                             f"and this run has none")
        if self.weight_iterations and self.volume_weight != "pressure":
            raise ValueError(f"{name('weight_iterations')} applies to the energy form's {name('weight')} "
                             f"'pressure', not {self.volume_weight!r} ({self.formulation})")
        if self.stiff and self.h_from == "phase":
            raise ValueError(f"{name('h_from')} 'phase' takes its weights from ideal gases: this run has a "
                             f"stiffened gas")
        for k, eos in enumerate(self.material_table):
            if eos.kind not in form_cls.equations_of_state:
                raise ValueError(f"formulation {self.formulation!r} takes the equations of state "
                                 f"{', '.join(form_cls.equations_of_state)}, not material {k}'s {eos.kind!r}")
        if self.alpha_switch and not self.alpha_min <= self.alpha:
            raise ValueError(f"{name('alpha_min')} must be in [0, alpha = {self.alpha}], "
                             f"got {self.alpha_min}")


#: The declared fields: name -> Param.
DECLARED = {f.name: f.metadata["param"] for f in fields(SimConfig) if "param" in f.metadata}
#: The declared fields: name -> the scene parameter's key ("sph.eta", "eos.gamma").
PARAMETER_KEYS = {f.name: f"{f.metadata['section']}.{f.name}" for f in fields(SimConfig) if f.metadata}
#: The scene parameters of the engine (key -> Param), every scene's (tisph.scenes.base).
PARAMETERS = {PARAMETER_KEYS[name]: declared for name, declared in DECLARED.items()}
