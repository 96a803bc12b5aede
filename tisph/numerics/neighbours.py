"""Dynamic uniform-grid neighbour search with periodic minimum image and variable support radii.

Every step the particles are counting-sorted by cell and the particle data reordered so that a
cell's particles are contiguous (locality).  A pair (i, j) interacts when r_ij < max(H_i, H_j),
the support of the seed's symmetrised kernel Wbar_ij = [W(r, H_i) + W(r, H_j)] / 2.

Cells need not be as wide as the largest support.  Each cell records the largest H among its
particles (``cell_hmax``) and the largest H of any particle whose support reaches the cell
(``cell_reach``, found by scattering every cell's ``cell_hmax`` onto the cells it covers with an
exact float max).  A particle then visits only the cells within R = max(H_i, cell_reach) of it:
row by row along the last axis, the cells of a row that the disc (sphere) of radius R touches,
which are contiguous in the store, so each row is one loop over a particle range (two where it
wraps round the box).  High density contrasts (a few large-H particles among many small-H ones)
therefore cost only where they are.

Determinism: the sort is stable (serial scatter in particle order), reductions are integer
atomics or exact float maxima, and every pair sum is a gather in a fixed order.
"""
import logging
import math
from typing import Optional

import numpy as np
import taichi as ti

from tisph import backend
from tisph.numerics.particles import ParticleStore

log = logging.getLogger(__name__)

_HIST_BINS = 64


class GridError(RuntimeError):
    """The grid cannot represent the particle configuration (e.g. a support wider than half the box)."""


@ti.data_oriented
class NeighbourGrid:
    """Uniform periodic cell grid over the store's box for the particles of ``store``.

    ``box`` (optional) sets the store's box.  ``cell_fraction`` sets the cell width relative to
    the median support radius; ``max_cells`` caps the number of cells (default N + 64 for the N
    particles in use: a cell one median support wide holds about (2 eta)^d particles, so N cells
    leave a wide margin): when the ideal width would need more, cells are widened, never
    overflowed.  The cell fields are sized for the store's capacity, the cell budget follows the
    particles in use, so a grid gives every run the cells a grid of its exact size would.
    """

    def __init__(self, store: ParticleStore, box=None, *, cell_fraction: float = 1.0,
                 max_cells: Optional[int] = None, track_candidates: bool = False,
                 carry=((), (), ()), resize_interval: int = 16, serial: Optional[bool] = None):
        self.store = store
        self.dim = store.dim
        if box is not None:
            store.resize(store.n, box)  # checks the box
        if cell_fraction <= 0:
            raise ValueError(f"cell_fraction must be positive, got {cell_fraction}")
        self.cell_fraction = float(cell_fraction)
        self._max_cells = None if max_cells is None else int(max_cells)
        allocated = int(max_cells or store.capacity + 64)
        real = store.real
        d = self.dim
        slots = store.capacity
        self.cell_key = ti.field(ti.i32, slots)
        self.order = ti.field(ti.i32, slots)
        self.cell_count = ti.field(ti.i32, allocated)
        self.cell_start = ti.field(ti.i32, allocated + 1)
        self.cell_hmax = ti.field(real, allocated)
        self.cell_reach = ti.field(real, allocated)
        self.ncell = ti.Vector.field(d, ti.i32, ())
        self.width = ti.Vector.field(d, real, ())
        self.h_hist = ti.field(ti.i32, _HIST_BINS)
        self.track_candidates = track_candidates
        # light loops serial for small runs (compiled in: an engine serves one side of the threshold)
        self.serial = backend.serial_loops(slots) if serial is None else bool(serial)
        self.candidates = ti.field(ti.i64, slots) if track_candidates else None
        self.interactions = ti.field(ti.i64, slots) if track_candidates else None
        self._big = 1e300 if real == ti.f64 else 1e30
        self.resize_interval = max(1, int(resize_interval))
        self.carry_vectors, self.carry_scalars, self.carry_ints = (tuple(c) for c in carry)
        # one staging buffer per carried field: the reorder is then two parallel loops over all
        # fields together (a parallel loop costs tens of microseconds to launch on the CPU)
        self.staging_vectors = tuple(ti.Vector.field(f.n, f.dtype, f.shape) for f in self.carry_vectors)
        self.staging_scalars = tuple(ti.field(f.dtype, f.shape) for f in self.carry_scalars + self.carry_ints)
        self.reach_updates = 0  # never reset: a count of the cell supports' changes, for a cache's key
        self.reset()

    @property
    def n(self) -> int:
        return self.store.n

    @property
    def box(self) -> tuple:
        return self.store.box

    @property
    def capacity(self) -> int:
        """The most cells the grid may use for the current particle count (default N + 64)."""
        return self._max_cells if self._max_cells is not None else self.store.n + 64

    def reset(self) -> None:
        """Forget the cell layout and build count: the next :meth:`build` chooses cells afresh."""
        self.n_cells = 1
        self.shape = (1,) * self.dim
        self.rebuilds = 0

    # -- choosing the cell width ----------------------------------------------------------
    @ti.kernel
    def _h_stats(self) -> (ti.f64, ti.f64):
        lo = ti.cast(self._big, ti.f64)
        hi = ti.cast(0.0, ti.f64)
        ti.loop_config(serialize=self.serial)
        for i in range(self.store.size()):
            ti.atomic_min(lo, ti.cast(self.store.h[i], ti.f64))
            ti.atomic_max(hi, ti.cast(self.store.h[i], ti.f64))
        return lo, hi

    @ti.kernel
    def _h_histogram(self, log_hmin: ti.f64, inv_bin: ti.f64):
        for b in range(_HIST_BINS):
            self.h_hist[b] = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.store.size()):
            b = ti.cast((ti.log(ti.cast(self.store.h[i], ti.f64)) - log_hmin) * inv_bin, ti.i32)
            b = ti.min(ti.max(b, 0), _HIST_BINS - 1)
            ti.atomic_add(self.h_hist[b], 1)

    def support_range(self) -> tuple:
        """(min H, max H) over all particles."""
        lo, hi = self._h_stats()
        return float(lo), float(hi)

    def choose_cells(self) -> None:
        """Set the cell width from the median support radius; check the supports fit the box."""
        hmin, hmax = self.support_range()
        if not (math.isfinite(hmin) and math.isfinite(hmax)) or hmin <= 0:
            raise GridError(f"support radii out of range: min {hmin}, max {hmax}")
        if hmax >= 0.5 * min(self.box):
            raise GridError(
                f"a support radius ({hmax:.4g}) reaches half the periodic box ({min(self.box):.4g}): "
                "too few particles for this kernel and eta")
        if hmax > hmin * 1.0001:
            span = math.log(hmax) - math.log(hmin)
            self._h_histogram(math.log(hmin), _HIST_BINS / span * (1 - 1e-12))
            hist = self.h_hist.to_numpy()
            cum = np.cumsum(hist)
            b = int(np.searchsorted(cum, 0.5 * cum[-1]))
            h_median = math.exp(math.log(hmin) + (b + 0.5) * span / _HIST_BINS)
        else:
            h_median = hmin
        width = self.cell_fraction * h_median
        while True:
            shape = tuple(max(1, int(L / width)) for L in self.box)
            if int(np.prod(shape)) <= self.capacity:
                break
            width *= 1.1
        if shape != self.shape:
            log.debug("grid %s cells (width %.4g, median H %.4g)", shape, width, h_median)
        self._set_shape(shape)

    @ti.kernel
    def _set_cells(self, shape: ti.types.ndarray(dtype=ti.i32, ndim=1),
                   width: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for k in ti.static(range(self.dim)):
            self.ncell[None][k] = shape[k]
            self.width[None][k] = ti.cast(width[k], self.store.real)

    def _set_shape(self, shape) -> None:
        self.shape = tuple(int(s) for s in shape)
        self.n_cells = int(np.prod(self.shape))
        self._set_cells(np.array(self.shape, dtype=np.int32),
                        np.array([L / s for L, s in zip(self.box, self.shape)], dtype=np.float64))

    def schedule_state(self) -> dict:
        """The grid shape and build counter, which fix when and how the next builds re-choose
        cells (a restart restores them so the particle order of every later step repeats)."""
        return {"shape": list(self.shape), "rebuilds": int(self.rebuilds)}

    def restore_schedule(self, shape, rebuilds: int) -> None:
        """Set the grid shape and build counter saved by :meth:`schedule_state`."""
        shape = tuple(int(s) for s in shape)
        if len(shape) != self.dim or min(shape) < 1:
            raise ValueError(f"grid shape {list(shape)} does not fit a {self.dim}D grid")
        if int(np.prod(shape)) > self.capacity:
            raise ValueError(f"grid shape {list(shape)} has more cells than the capacity {self.capacity}")
        if int(rebuilds) < 0:
            raise ValueError(f"grid build counter must be >= 0, got {rebuilds}")
        self._set_shape(shape)
        self.rebuilds = int(rebuilds)

    # -- geometry helpers (Taichi functions) ------------------------------------------------
    @ti.func
    def wrap(self, x):
        """Position wrapped into [0, box)."""
        y = x
        for k in ti.static(range(self.dim)):
            L = self.store.box_length[None][k]
            y[k] = x[k] - L * ti.floor(x[k] / L)
            if y[k] >= L:  # x a hair below 0 rounds to L
                y[k] -= L
        return y

    @ti.func
    def min_image(self, dx):
        """Minimum-image separation vector in the periodic box."""
        y = dx
        for k in ti.static(range(self.dim)):
            L = self.store.box_length[None][k]
            y[k] = dx[k] - L * ti.round(dx[k] / L)
        return y

    @ti.func
    def cell_coords(self, x):
        c = ti.Vector([0] * self.dim, dt=ti.i32)
        for k in ti.static(range(self.dim)):
            c[k] = ti.min(ti.cast(x[k] / self.width[None][k], ti.i32), self.ncell[None][k] - 1)
            c[k] = ti.max(c[k], 0)
        return c

    @ti.func
    def linear_index(self, c):
        idx = c[0]
        for k in ti.static(range(1, self.dim)):
            idx = idx * self.ncell[None][k] + c[k]
        return idx

    @ti.func
    def search_window(self, x, R):
        """First cell (unwrapped) and cell count per dimension covering [x - R, x + R]."""
        lo = ti.Vector([0] * self.dim, dt=ti.i32)
        cnt = ti.Vector([0] * self.dim, dt=ti.i32)
        for k in ti.static(range(self.dim)):
            w = self.width[None][k]
            nc = self.ncell[None][k]
            # clamped before the cast: a support wider than the box (or not finite) must not
            # overflow the index into a window outside [-n, 2n) (it then spans the whole axis)
            lo[k] = ti.cast(ti.max(ti.floor((x[k] - R) / w), -nc), ti.i32)
            hi = ti.cast(ti.min(ti.floor((x[k] + R) / w), 2 * nc), ti.i32)
            cnt[k] = hi - lo[k] + 1
            if cnt[k] >= nc:
                lo[k] = 0
                cnt[k] = nc
        return lo, cnt

    @ti.func
    def axis_gap(self, k: ti.template(), x, cell, full):
        """Distance along axis k from x to the (unwrapped) cell ``cell``; 0 when the window wraps fully."""
        gap = 0.0
        if not full:
            w = self.width[None][k]
            a = cell * w
            gap = ti.max(0.0, ti.max(a - x, x - (a + w)))
        return gap

    @ti.func
    def wrap_cell(self, k: ti.template(), c):
        nc = self.ncell[None][k]
        return (c % nc + nc) % nc

    @ti.func
    def wrap_near(self, k: ti.template(), c):
        """(wrapped index, image offset) of an unwrapped cell index c in [-n_k, 2 n_k) along axis k.

        The offset L_k (c - wrapped) / n_k puts a particle of the wrapped cell into cell c.  Search
        windows always lie in that range (they are narrower than the box, or exactly [0, n_k)),
        and comparisons are much cheaper here than the integer divisions of :meth:`wrap_cell`.
        """
        nc = self.ncell[None][k]
        L = self.store.box_length[None][k]
        wrapped = c
        shift = ti.cast(0.0, self.store.real)
        if c < 0:
            wrapped = c + nc
            shift = -L
        elif c >= nc:
            wrapped = c - nc
            shift = L
        return wrapped, shift

    # -- build ------------------------------------------------------------------------------
    @ti.kernel
    def _assign_cells(self, n_cells: ti.i32):
        # short loops over the cells run serially: cheaper than launching a parallel loop
        ti.loop_config(serialize=True)
        for c in range(n_cells):
            self.cell_count[c] = 0
        ti.loop_config(serialize=self.serial)
        for i in range(self.store.size()):
            xw = self.wrap(self.store.x[i])
            self.store.x[i] = xw
            key = self.linear_index(self.cell_coords(xw))
            self.cell_key[i] = key
            ti.atomic_add(self.cell_count[key], 1)

    @ti.kernel
    def _scan_and_scatter(self, n_cells: ti.i32):
        ti.loop_config(serialize=True)
        for c in range(n_cells + 1):
            if c == 0:
                self.cell_start[0] = 0
            else:
                self.cell_start[c] = self.cell_start[c - 1] + self.cell_count[c - 1]
        ti.loop_config(serialize=True)
        for c in range(n_cells):
            self.cell_count[c] = 0
        ti.loop_config(serialize=True)
        for i in range(self.store.size()):
            key = self.cell_key[i]
            slot = self.cell_start[key] + self.cell_count[key]
            self.cell_count[key] += 1
            self.order[slot] = i

    @ti.kernel
    def _permute(self):
        vectors = ti.static(tuple(zip(self.carry_vectors, self.staging_vectors)))
        scalars = ti.static(tuple(zip(self.carry_scalars + self.carry_ints, self.staging_scalars)))
        # parallel even for small runs: serialised, these copy loops made LLVM's compile hang for
        # some sets of carried fields (Taichi 1.7.4, LLVM 15)
        for k in range(self.store.size()):
            src = self.order[k]
            for f, buf in ti.static(vectors):
                buf[k] = f[src]
            for f, buf in ti.static(scalars):
                buf[k] = f[src]
        for k in range(self.store.size()):
            for f, buf in ti.static(vectors):
                f[k] = buf[k]
            for f, buf in ti.static(scalars):
                f[k] = buf[k]

    def build(self) -> None:
        """Counting-sort the particles by cell and reorder the carried store fields.

        The cell width is re-chosen from the support radii every ``resize_interval`` builds
        (it only affects speed: the search is exact for any width).
        """
        if self.rebuilds % self.resize_interval == 0:
            self.choose_cells()
        self._assign_cells(self.n_cells)
        self._scan_and_scatter(self.n_cells)
        self._permute()
        self.rebuilds += 1
        self.update_reach()

    @ti.kernel
    def _accept_h(self):
        ti.loop_config(serialize=self.serial)
        for i in range(self.store.size()):
            self.store.h[i] = self.store.scratch[i]

    @ti.func
    def _cell_gap2(self, k: ti.template(), c, home, cnt):
        """Squared distance along axis k between the boxes of cells ``home`` and (unwrapped) ``c``
        (boxes s cells apart are s - 1 widths apart); 0 when the window spans the whole axis."""
        g2 = ti.cast(0.0, self.store.real)
        if cnt < self.ncell[None][k]:
            g = ti.cast(ti.max(0, ti.abs(c - home) - 1), self.store.real) * self.width[None][k]
            g2 = g * g
        return g2

    @ti.kernel
    def _reach(self, n_cells: ti.i32):
        ti.loop_config(serialize=self.serial)
        for c in range(n_cells):
            hm = 0.0
            for p in range(self.cell_start[c], self.cell_start[c + 1]):
                hm = ti.max(hm, self.store.h[p])
            self.cell_hmax[c] = hm
            self.cell_reach[c] = hm
        ti.loop_config(serialize=self.serial)
        for c in range(n_cells):
            hm = self.cell_hmax[c]
            if hm > 0.0:
                cc = self.unravel(c)
                lo = ti.Vector([0] * self.dim, dt=ti.i32)
                cnt = ti.Vector([0] * self.dim, dt=ti.i32)
                for k in ti.static(range(self.dim)):
                    nc = self.ncell[None][k]
                    r = ti.cast(ti.min(ti.ceil(hm / self.width[None][k]), nc), ti.i32)  # no overflow
                    lo[k] = cc[k] - r
                    cnt[k] = 2 * r + 1
                    if cnt[k] >= nc:
                        lo[k] = 0
                        cnt[k] = nc
                hm2 = hm * hm
                if ti.static(self.dim == 1):
                    for a in range(cnt[0]):
                        if self._cell_gap2(0, lo[0] + a, cc[0], cnt[0]) < hm2:
                            t0, _ = self.wrap_near(0, lo[0] + a)
                            ti.atomic_max(self.cell_reach[t0], hm)
                elif ti.static(self.dim == 2):
                    for a in range(cnt[0]):
                        g0 = self._cell_gap2(0, lo[0] + a, cc[0], cnt[0])
                        if g0 < hm2:
                            t0, _ = self.wrap_near(0, lo[0] + a)
                            for b in range(cnt[1]):
                                if g0 + self._cell_gap2(1, lo[1] + b, cc[1], cnt[1]) < hm2:
                                    t1, _ = self.wrap_near(1, lo[1] + b)
                                    ti.atomic_max(self.cell_reach[t0 * self.ncell[None][1] + t1], hm)
                else:
                    for a in range(cnt[0]):
                        g0 = self._cell_gap2(0, lo[0] + a, cc[0], cnt[0])
                        if g0 < hm2:
                            t0, _ = self.wrap_near(0, lo[0] + a)
                            for b in range(cnt[1]):
                                g01 = g0 + self._cell_gap2(1, lo[1] + b, cc[1], cnt[1])
                                if g01 < hm2:
                                    t1, _ = self.wrap_near(1, lo[1] + b)
                                    t01 = t0 * self.ncell[None][1] + t1
                                    for e in range(cnt[2]):
                                        if g01 + self._cell_gap2(2, lo[2] + e, cc[2], cnt[2]) < hm2:
                                            t2, _ = self.wrap_near(2, lo[2] + e)
                                            ti.atomic_max(self.cell_reach[t01 * self.ncell[None][2] + t2], hm)

    @ti.func
    def unravel(self, c):
        """Cell coordinates of linear cell index c (last dimension fastest)."""
        return self.unravel_in(c, self.ncell[None])

    @ti.func
    def unravel_in(self, t, shape):
        out = ti.Vector([0] * self.dim, dt=ti.i32)
        rem = t
        for kk in ti.static(range(self.dim)):
            out[self.dim - 1 - kk] = rem % shape[self.dim - 1 - kk]
            rem = rem // shape[self.dim - 1 - kk]
        return out

    def update_reach(self, accept_h: bool = False) -> None:
        """Recompute each cell's largest support and the largest support reaching it.

        With ``accept_h`` the proposed supports in ``store.scratch`` are first copied into ``h``.
        """
        if accept_h:
            self._accept_h()
        self._reach(self.n_cells)
        self.reach_updates += 1  # cell_hmax and cell_reach changed (tisph.numerics.colouring reads it)

    # -- the gather loop --------------------------------------------------------------------
    def make_gather(self, body, reduce, own_support: bool = False):
        """A Taichi function ``gather(i, init)`` folding ``reduce(acc, body(i, j, dx, r))`` over
        every j with r_ij < max(H_i, H_j) (j = i included, with dx = 0), or with ``own_support``
        over r_ij < H_i only: a body that vanishes outside i's own support is then not visited
        there, and the search window is i's support, not its cell's reach.

        ``body`` and ``reduce`` are Taichi functions; ``dx`` is the minimum-image x_i - x_j.
        """
        visit_range = self._range_visitor(body, reduce, own_support)
        return self._window_gather(self._row_visitor(visit_range), own_support)

    def make_half_gather(self, body, reduce):
        """:meth:`make_gather` over the pairs r_ij < max(H_i, H_j) with j > i only: each unordered
        pair once, from its particle of the lower index.  Every such pair lies in i's search window
        (the window's reach covers any support that reaches i's cell), and, the store being sorted
        by cell, j is in i's cell after it or in another cell of the window (the symmetric passes,
        :mod:`tisph.numerics.colouring`)."""
        visit_range = self._range_visitor(body, reduce, False, after=True)
        return self._window_gather(self._row_visitor(visit_range), False)

    def _range_visitor(self, body, reduce, own_support: bool, after: bool = False):
        """The Taichi function folding the pairs of a contiguous range of particles (:meth:`make_gather`;
        ``after``: only the j > i, :meth:`make_half_gather`)."""
        grid, store, track = self, self.store, self.track_candidates

        @ti.func
        def visit_range(i, xs, Hi, first, last, acc, exact_image):
            """Fold the pairs of the particles first..last-1 (whole cells, contiguous in the store);
            ``xs`` is x_i minus the periodic shift of their image, so dx = xs - x_j directly,
            unless the window wraps a whole axis (``exact_image`` 0: minimum image per pair)."""
            result = acc
            examined = 0
            hits = 0
            start = first
            if ti.static(after):
                start = ti.max(first, i + 1)
            for j in range(start, last):
                dx = xs - store.x[j]
                if not exact_image:
                    dx = grid.min_image(dx)
                r2 = dx.dot(dx)
                Hij = Hi
                if ti.static(not own_support):
                    Hij = ti.max(Hi, store.h[j])
                if ti.static(track):
                    examined += 1
                if r2 < Hij * Hij:
                    if ti.static(track):
                        hits += 1
                    result = reduce(result, body(i, j, dx, ti.sqrt(r2)))
            if ti.static(track):
                grid.candidates[i] += examined
                grid.interactions[i] += hits
            return result

        return visit_range

    def _row_visitor(self, visit_range):
        """The Taichi function folding the cells of one row along the last axis with ``visit_range``."""
        grid, store, dim = self, self.store, self.dim

        @ti.func
        def visit_row(i, xs, Hi, base, x_last, reach2, acc, exact, full_last):
            """Fold the cells of one row along the last axis (linear indices base + c) that a
            disc of squared radius ``reach2`` around x_last can touch: one contiguous particle
            range, or two where the row wraps round the box (in unwrapped order).  The pair body
            is inlined twice, for the single range and in a loop over the two ranges of a
            wrapping row: every further inlined copy adds compile time to every start-up."""
            k = ti.static(dim - 1)
            nc = grid.ncell[None][k]
            L = store.box_length[None][k]
            first0, last0, xs_0 = 0, 0, xs
            first1, last1, xs_1 = 0, 0, xs
            segments = 1
            ex = ti.cast(exact, ti.i32)
            whole = full_last
            if not full_last:
                w = grid.width[None][k]
                half = ti.sqrt(ti.max(reach2, 0.0)) * (1.0 + 1e-9)  # padded: the pair test is exact
                lo = ti.cast(ti.floor((x_last - half) / w), ti.i32)
                hi = ti.cast(ti.floor((x_last + half) / w), ti.i32)
                if hi - lo + 1 >= nc:
                    whole = True
                    ex = 0  # the padded row spans the whole axis: minimum image per pair
                elif lo < 0:
                    segments = 2
                    first0, last0 = grid.cell_start[base + lo + nc], grid.cell_start[base + nc]
                    if exact:
                        xs_0[k] += L
                    first1, last1 = grid.cell_start[base], grid.cell_start[base + hi + 1]
                elif hi >= nc:
                    segments = 2
                    first0, last0 = grid.cell_start[base + lo], grid.cell_start[base + nc]
                    first1, last1 = grid.cell_start[base], grid.cell_start[base + hi - nc + 1]
                    if exact:
                        xs_1[k] -= L
                else:
                    first0, last0 = grid.cell_start[base + lo], grid.cell_start[base + hi + 1]
            if whole:
                first0, last0 = grid.cell_start[base], grid.cell_start[base + nc]
            result = acc
            if segments == 1:
                result = visit_range(i, xs_0, Hi, first0, last0, result, ex)
            else:
                for seg in range(2):
                    first, last, xw = first0, last0, xs_0
                    if seg == 1:
                        first, last, xw = first1, last1, xs_1
                    result = visit_range(i, xw, Hi, first, last, result, ex)
            return result

        return visit_row

    def _window_gather(self, visit_row, own_support: bool):
        """The gather (:meth:`make_gather`): each row of cells of i's search window folded by visit_row."""
        grid, store, dim = self, self.store, self.dim

        @ti.func
        def gather(i, init):
            acc = init
            xi = store.x[i]
            Hi = store.h[i]
            R = Hi
            if ti.static(not own_support):
                R = ti.max(Hi, grid.cell_reach[grid.linear_index(grid.cell_coords(xi))])
            R2 = R * R
            lo, cnt = grid.search_window(xi, R)
            full0 = cnt[0] == grid.ncell[None][0]
            if ti.static(dim == 1):
                acc = visit_row(i, xi, Hi, 0, xi[0], R2, acc, not full0, full0)
            elif ti.static(dim == 2):
                full1 = cnt[1] == grid.ncell[None][1]
                exact = not (full0 or full1)
                for a in range(cnt[0]):
                    g0 = grid.axis_gap(0, xi[0], lo[0] + a, full0)
                    c0, s0 = grid.wrap_near(0, lo[0] + a)
                    if g0 < R:
                        xs = xi
                        if exact:
                            xs[0] -= s0
                        acc = visit_row(i, xs, Hi, c0 * grid.ncell[None][1], xi[1], R2 - g0 * g0, acc, exact,
                                        full1)
            else:
                full1 = cnt[1] == grid.ncell[None][1]
                full2 = cnt[2] == grid.ncell[None][2]
                exact = not (full0 or full1 or full2)
                for a in range(cnt[0]):
                    g0 = grid.axis_gap(0, xi[0], lo[0] + a, full0)
                    c0, s0 = grid.wrap_near(0, lo[0] + a)
                    if g0 < R:
                        xs0 = xi
                        if exact:
                            xs0[0] -= s0
                        for b in range(cnt[1]):
                            g1 = grid.axis_gap(1, xi[1], lo[1] + b, full1)
                            c1, s1 = grid.wrap_near(1, lo[1] + b)
                            g01 = g0 * g0 + g1 * g1
                            if g01 < R2:
                                xs = xs0
                                if exact:
                                    xs[1] -= s1
                                base = (c0 * grid.ncell[None][1] + c1) * grid.ncell[None][2]
                                acc = visit_row(i, xs, Hi, base, xi[2], R2 - g01, acc, exact, full2)
            return acc

        return gather

    # -- candidate statistics (only when track_candidates) ----------------------------------
    @ti.kernel
    def reset_candidates(self):
        for i in range(self.store.size()):
            self.candidates[i] = 0
            self.interactions[i] = 0

    def candidate_ratio(self) -> float:
        """Candidate pairs examined per interacting pair since the last reset."""
        if not self.track_candidates:
            raise RuntimeError("grid was built without track_candidates")
        cand = int(self.candidates.to_numpy()[:self.store.n].sum())
        hits = int(self.interactions.to_numpy()[:self.store.n].sum())
        return cand / max(hits, 1)
