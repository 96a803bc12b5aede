"""Particle store: Taichi fields in struct-of-arrays layout, only the fields a run needs.

A store holds up to ``capacity`` particles (default: exactly ``n``) of dimension ``dim``; the
kernels loop over the first :attr:`ParticleStore.n` of them, a count kept in a field, so one
store and the kernels compiled for it serve runs of any size up to its capacity
(:mod:`tisph.numerics.engine`).  The periodic box is a field too, for the same reason.  The
fields are those of :mod:`tisph.numerics.fields`, each allocated only when the run needs it (the
Balsara switch, the Morris & Monaghan switch, the phase weights, the linear gradients or the
reconstruction), and the formulation's own (``fields``: ``q`` for the energy forms, ``gradh`` for
the grad-h forms; tisph.numerics.formulations.base).
"""

import numpy as np
import taichi as ti

from tisph import backend
from tisph.numerics import fields as declared
from tisph.numerics.eos import MAX_MATERIALS, TABLE_COLUMNS
from tisph.numerics.state import ParticleState

CONSTANTS = ("gamma_minus_1", "gamma_gamma_minus_1", "support_target", "cfl", "acc_cfl", "u_floor",
             "alpha", "beta", "alpha_min", "alpha_decay", "alpha_u", "reconstruct_shock", "weight_alpha")
"""The run's scalar parameters the kernels read (gamma - 1, gamma (gamma - 1), (2 eta)^d, the
time-step factors, the energy floor, the viscosity and conductivity coefficients and the
reconstruction's shock threshold, the pressure weight's exponent): one field, so
a new run sets them without recompiling anything (tisph.numerics.engine)."""
_CONSTANT_SLOT = {name: k for k, name in enumerate(CONSTANTS)}
_INT_TYPES = (ti.i8, ti.i32, ti.i64)
_TYPE_BYTES = {ti.f64: 8, ti.f32: 4, ti.i64: 8, ti.i32: 4, ti.i8: 1, ti.u64: 8, ti.u32: 4, ti.u8: 1}


def field_bytes(field) -> int:
    """Bytes of one Taichi field: entries x components x the size of its element type."""
    entries = int(np.prod(field.shape)) if field.shape else 1
    components = field.n * field.m if isinstance(field, ti.MatrixField) else 1
    return entries * components * _TYPE_BYTES[field.dtype]
_HOST_TYPES = {ti.f64: np.float64, ti.f32: np.float32}


@ti.data_oriented
class ParticleStore:
    """Per-particle fields: one attribute per declared field (tisph.numerics.fields), None where
    the run does not need it; ``particle_fields`` lists the declarations of those it holds."""

    def __init__(self, n: int, dim: int, *, fields: tuple = (), curl: bool = False, alpha: bool = False,
                 linear_gradient: bool = False, reconstruct: bool = False, phase: bool = False,
                 materials: bool = False, stiff: bool = False, weight: bool = False, continuity: bool = False,
                 capacity: int = 0):
        if n <= 0:
            raise ValueError(f"a store needs at least one particle, got {n}")
        if dim not in (1, 2, 3):
            raise ValueError(f"dimension must be 1, 2 or 3, got {dim}")
        real = backend.real()
        self.dim = dim
        self.real = real
        self.capacity = n = max(int(n), int(capacity))
        self._n = n
        self.count = ti.field(ti.i32, ())  # particles in use: the kernels' loop bound
        self.box_length = ti.Vector.field(dim, real, ())  # periodic box edge lengths
        self.box = (1.0,) * dim
        self.constants = ti.field(real, len(CONSTANTS))
        self._constants = np.zeros(len(CONSTANTS))
        self._transfers = {}  # names -> (kernel, layout, real columns, int columns)
        self.has_curl = curl
        # stiff: a material table with a stiffened gas (p_inf > 0, tisph.numerics.eos), compiled in;
        # weight: the energy form's volume weight from stored volumes (sph.weight = lagged, pressure or
        # continuity); continuity: the stiffened gases' volumes integrated in time (sph.weight = continuity)
        if stiff and not materials:
            raise ValueError("a stiffened gas needs the material table (a run of several materials)")
        self.stiff = stiff
        allocated = {"always": True, "curl": curl, "alpha": alpha, "phase": phase, "reconstruct": reconstruct,
                     "correction": linear_gradient or reconstruct, "materials": materials, "weight": weight,
                     "continuity": continuity}
        # with several materials, each one's row of constants (tisph.numerics.eos.TABLE_COLUMNS)
        self.material_table = ti.field(real, (MAX_MATERIALS, len(TABLE_COLUMNS))) if materials else None
        types = {"real": real, "i8": ti.i8, "i32": ti.i32, "i64": ti.i64}
        for f in fields:
            if hasattr(self, f.name) or f.name in {c.name for c in declared.PARTICLE_FIELDS}:
                raise ValueError(f"a formulation's field {f.name!r} clashes with a store field")
        self.extra_fields = tuple(f.name for f in fields)
        # the fields this store holds, in declaration order, the formulation's own after the common ones
        self.particle_fields = tuple(f for f in declared.PARTICLE_FIELDS + tuple(fields) if allocated[f.when])
        for f in declared.PARTICLE_FIELDS + tuple(fields):
            setattr(self, f.name, None)
        for f in self.particle_fields:
            width, dtype = f.width(dim), types[f.dtype]
            setattr(self, f.name, ti.Vector.field(width, dtype, n) if width else ti.field(dtype, n))

    @property
    def n(self) -> int:
        """The number of particles in use (at most :attr:`capacity`)."""
        return self._n

    @ti.func
    def size(self):
        """The number of particles in use, inside a kernel."""
        return self.count[None]

    @ti.func
    def constant(self, name: ti.template()):
        """The run constant ``name`` (one of :data:`CONSTANTS`), inside a kernel."""
        return self.constants[ti.static(_CONSTANT_SLOT[name])]

    @ti.func
    def material_constant(self, i, name: ti.template()):
        """Particle i's entry ``name`` (one of tisph.numerics.eos.TABLE_COLUMNS) of the material table."""
        return self.material_table[self.material[i], ti.static(TABLE_COLUMNS.index(name))]

    def set_materials(self, table: np.ndarray) -> None:
        """Set the material table (tisph.numerics.eos.table_array)."""
        self.material_table.from_numpy(np.asarray(table).astype(_HOST_TYPES[self.real]))

    def set_constants(self, **values) -> None:
        """Set run constants by name (the others keep their values)."""
        for name, value in values.items():
            self._constants[_CONSTANT_SLOT[name]] = float(value)
        self.constants.from_numpy(self._constants.astype(_HOST_TYPES[self.real]))

    @ti.kernel
    def _set_extent(self, n: ti.i32, box: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        self.count[None] = n
        for k in ti.static(range(self.dim)):
            self.box_length[None][k] = ti.cast(box[k], self.real)

    def resize(self, n: int, box) -> None:
        """Use the first ``n`` particle slots, in the periodic box ``box`` (one length per axis)."""
        n = int(n)
        if not 0 < n <= self.capacity:
            raise ValueError(f"a store of capacity {self.capacity} cannot hold {n} particles")
        box = tuple(float(b) for b in box)
        if len(box) != self.dim or min(box) <= 0:
            raise ValueError(f"box {list(box)} does not fit a {self.dim}D store")
        self._n = n
        self.box = box
        self._set_extent(n, np.array(box, dtype=np.float64))

    # -- host transfer ------------------------------------------------------------------
    def _transfer(self, names: tuple, outward: bool):
        """A kernel copying the fields ``names`` (the present ones) between the store and two host
        arrays, reals (float64) and integers (int64), column by column; built once per set of
        names and direction (one kernel instead of one Taichi copy kernel per field)."""
        key = (names, outward)
        if key in self._transfers:
            return self._transfers[key]
        layout, reals, ints = [], 0, 0
        for name in names:
            f = getattr(self, name, None)
            if f is None:
                continue
            if isinstance(f, ti.MatrixField):
                layout.append((name, f, 0, reals, f.n))
                reals += f.n
            elif f.dtype in _INT_TYPES:
                layout.append((name, f, 2, ints, 1))
                ints += 1
            else:
                layout.append((name, f, 1, reals, 1))
                reals += 1
        store = self

        @ti.kernel
        def copy(real_cols: ti.types.ndarray(dtype=ti.f64, ndim=2),
                 int_cols: ti.types.ndarray(dtype=ti.i64, ndim=2)):
            for i in range(store.count[None]):
                for _, f, kind, col, width in ti.static(layout):
                    if ti.static(kind == 0):
                        for k in ti.static(range(width)):
                            if ti.static(outward):
                                real_cols[i, col + k] = ti.cast(f[i][k], ti.f64)
                            else:
                                f[i][k] = ti.cast(real_cols[i, col + k], store.real)
                    elif ti.static(kind == 1):
                        if ti.static(outward):
                            real_cols[i, col] = ti.cast(f[i], ti.f64)
                        else:
                            f[i] = ti.cast(real_cols[i, col], store.real)
                    else:
                        if ti.static(outward):
                            int_cols[i, col] = ti.cast(f[i], ti.i64)
                        else:
                            f[i] = ti.cast(int_cols[i, col], f.dtype)

        self._transfers[key] = (copy, layout, reals, ints)
        return self._transfers[key]

    def write(self, values: dict) -> None:
        """Set the first ``n`` entries of the named fields from host arrays, shape (n,) or (n, d)."""
        copy, layout, reals, ints = self._transfer(tuple(values), outward=False)
        real_cols = np.zeros((self._n, max(reals, 1)))
        int_cols = np.zeros((self._n, max(ints, 1)), dtype=np.int64)
        for name, _, kind, col, width in layout:
            a = np.asarray(values[name])
            shape = (self._n, width) if kind == 0 else (self._n,)
            if a.shape != shape:
                raise ValueError(f"field {name!r} takes shape {shape}, got {a.shape}")
            if kind == 2:
                int_cols[:, col] = a
            else:
                real_cols[:, col:col + width] = a.reshape(self._n, width)
        copy(real_cols, int_cols)

    def put(self, name: str, values) -> None:
        """Set the first ``n`` entries of field ``name`` from a host array (cast to its type)."""
        if getattr(self, name, None) is None:
            raise ValueError(f"this store has no field {name!r}")
        self.write({name: values})

    def load(self, state: ParticleState) -> None:
        """Copy a host state into the fields (velocities and energies taken as synchronised)."""
        if state.n > self.capacity or state.dim != self.dim:
            raise ValueError(f"state has {state.n} particles in {state.dim}D, store holds up to "
                             f"{self.capacity} in {self.dim}D")
        self.resize(state.n, state.box if state.box is not None else self.box)
        values = {}
        for f in self.particle_fields:
            source = f.name if f.role == "state" else f.initial
            if isinstance(source, str):
                values[f.name] = getattr(state, source)
            elif source is not None:
                width = f.width(self.dim)
                values[f.name] = np.full((self._n, width) if width else self._n, float(source))
        self.write(values)

    def arrays(self, names) -> dict:
        """The named fields as float64/int64 numpy arrays in the store's current (cell) order
        (vectors with shape (n, d)); names of fields this store lacks are left out."""
        copy, layout, reals, ints = self._transfer(tuple(names), outward=True)
        real_cols = np.empty((self._n, max(reals, 1)))
        int_cols = np.empty((self._n, max(ints, 1)), dtype=np.int64)
        copy(real_cols, int_cols)
        out = {}
        for name, _, kind, col, width in layout:
            if kind == 0:
                out[name] = real_cols[:, col:col + width].copy()
            elif kind == 1:
                out[name] = real_cols[:, col].copy()
            else:
                out[name] = int_cols[:, col].copy()
        return out

    def bytes_per_particle(self) -> float:
        """Bytes of particle data per particle: every field with one entry per particle slot, the
        optional ones this store holds included (the neighbour grid is separate)."""
        per_particle = [value for value in vars(self).values() if isinstance(value, ti.Field)
                        and value is not self.constants and value.shape == (self.capacity,)]
        return sum(field_bytes(f) for f in per_particle) / self.capacity
