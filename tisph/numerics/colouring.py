"""Block colouring of the neighbour grid for the symmetric pair passes (each pair once, no atomics).

A symmetric pass visits every unordered pair once, from the particle of the lower index
(:meth:`tisph.numerics.neighbours.NeighbourGrid.make_half_gather`), and adds the pair's terms to
both particles.  A particle's pairs write to the particles of the cells within R_k =
floor(H_max / w_k) + 1 cells of its own along each axis k (H_max the largest support, w_k the
cell width: every search window lies inside them).  The cells are grouped into blocks of at least
B_k = 2 R_k cells per axis (the last block of an axis takes the cells left over), and the blocks
coloured like a chessboard along each axis: 0, 1, 0, 1, ..., with a third colour for the last
block where an axis has an odd number of them, so that two blocks of one colour are at least one
block apart also across the periodic boundary.  Their write sets, the blocks widened by R_k
cells, then never meet.  The colours run one after the other (2^d to 3^d of them), the blocks of
a colour in parallel, each block's cells and particles in order by one thread, so every particle
receives its terms in one fixed order: colour by colour, within a colour from the one block that
writes to it, pair by pair.  The sums are the same for any number of threads, and a restart
repeats them bit for bit (the particles' order is the grid's, which a restart rebuilds).  Few,
long parallel loops matter on the CPU: a loop of a millisecond or less runs on the calling thread
alone before the pool's other threads wake up.
"""
import math

import numpy as np
import taichi as ti


def axis_blocks(n: int, reach: int) -> tuple:
    """The blocks of one axis of ``n`` cells for a write reach of ``reach`` cells: (first cells,
    one past the last cells, colours) of each block."""
    size = 2 * reach
    count = max(1, n // size)
    lo = np.arange(count) * size
    hi = np.append(lo[1:], n)
    colour = np.arange(count) % 2
    if count % 2 == 1 and count > 1:
        colour[-1] = 2
    return lo, hi, colour


@ti.data_oriented
class BlockColouring:
    """The colours of a :class:`tisph.numerics.neighbours.NeighbourGrid`'s cell blocks
    (:meth:`update` after each build or change of H): the blocks of colour k are
    ``lo[start[k]:start[k + 1]]`` (first cell per axis) to ``hi`` (one past the last)."""

    def __init__(self, grid):
        self.grid = grid
        self.dim = grid.dim
        allocated = grid.cell_count.shape[0]
        self.lo = ti.Vector.field(self.dim, ti.i32, allocated)
        self.hi = ti.Vector.field(self.dim, ti.i32, allocated)
        self.largest = ti.field(grid.store.real, ())
        self.counts = [1]  # blocks per colour, from the last update
        self._layout = None  # (cells per axis, reach per axis) of the stored blocks
        self._reach_seen = None  # the grid's reach_updates at the last update

    @ti.kernel
    def _largest_support(self, n_cells: ti.i32) -> ti.f64:
        self.largest[None] = 0.0
        ti.loop_config(serialize=True)  # a few thousand cells: no parallel launch
        for c in range(n_cells):
            ti.atomic_max(self.largest[None], self.grid.cell_hmax[c])
        return ti.cast(self.largest[None], ti.f64)

    def update(self) -> list:
        """Group and colour the blocks for the grid's current cells and supports (nothing to do
        when the grid's cell supports have not changed since the last call, blocks stored anew only
        when the layout changes); returns the number of blocks of each colour."""
        grid = self.grid
        if grid.reach_updates == self._reach_seen:  # the cells' supports are those of the last update
            return self.counts
        self._reach_seen = grid.reach_updates
        largest = self._largest_support(grid.n_cells)
        shape = tuple(int(n) for n in grid.shape)
        reach = tuple(math.floor(largest * (1.0 + 1e-6) / (float(grid.box[k]) / shape[k])) + 1
                      for k in range(self.dim))
        if (shape, reach) != self._layout:
            axes = [axis_blocks(shape[k], reach[k]) for k in range(self.dim)]
            index = np.meshgrid(*[np.arange(len(a[0])) for a in axes], indexing="ij")
            colours = [int(a[2].max()) + 1 for a in axes]
            colour = np.zeros(index[0].shape, dtype=np.int64)
            for k in range(self.dim):
                colour = colour * colours[k] + axes[k][2][index[k]]
            order = np.argsort(colour.ravel(), kind="stable")
            lo = np.stack([axes[k][0][index[k]].ravel()[order] for k in range(self.dim)], axis=1)
            hi = np.stack([axes[k][1][index[k]].ravel()[order] for k in range(self.dim)], axis=1)
            count = len(order)
            padded = np.zeros((self.lo.shape[0], self.dim), dtype=np.int32)
            padded[:count] = lo
            self.lo.from_numpy(padded)
            padded[:count] = hi
            self.hi.from_numpy(padded)
            self.counts = [int(k) for k in np.bincount(colour.ravel(), minlength=int(np.prod(colours)))]
            self._layout = (shape, reach)
        return self.counts
