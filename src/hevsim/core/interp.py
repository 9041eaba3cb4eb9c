"""O(1) linear interpolation on uniform grids, clamped at the ends.

All tables of a run live in one flat float64 array ``tab``; table ``M`` starts at
``p[P_TABLES + 3M]`` with shape ``p[P_TABLES + 3M + 1]`` (x ``p[P_TABLES + 3M + 2]``). A grid is
described by its first point ``x0`` and the inverse of its spacing ``inv_dx``. Passing one
array instead of a tuple of tables keeps the call overhead of the controllers and the plant
small (measured: ~100 ns per call saved). Packing resamples every map onto such grids
(DESIGN.md §3: binary search on uneven breakpoints doubled the run time).

The grid sizes are compared as the floats they are stored as (``p[base + 1] - 1.0`` is
exactly ``float(n - 1)``: whole numbers far below 2**53); only the indices into ``tab`` are
converted to integers (a float-int round trip per size and lookup, in the plant's derivative
~20 of its ~60 conversions, saved).

Reads of ``tab`` go through :data:`IDX`, unsigned: numba then skips the negative-index
wraparound (a shift, a mask and an add, or a compare and a move, per read; the indices here
are never negative, the grids clamp them).
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from .jit import inline_kernel

#: the index type of every ``tab`` read (unsigned: no wraparound code)
IDX = np.uintp


@inline_kernel
def lookup1(tab, p, table, x0, inv_dx, x):
    """Value of 1-D table number ``table`` at ``x``, clamped to its grid."""
    base = L.P_TABLES + 3 * table
    off = int(p[base])
    n_f = p[base + 1]
    s = (x - x0) * inv_dx
    if s <= 0.0:
        return tab[IDX(off)]
    if s >= n_f - 1.0:
        return tab[IDX(off + int(n_f) - 1)]
    i = int(s)
    f = s - i
    return tab[IDX(off + i)] + f * (tab[IDX(off + i + 1)] - tab[IDX(off + i)])


@inline_kernel
def lookup2(tab, p, table, x0, inv_dx, y0, inv_dy, x, y):
    """Bilinear value of 2-D table number ``table`` (row-major ``[ix, iy]``) at (x, y)."""
    base = L.P_TABLES + 3 * table
    off = int(p[base])
    nx_f = p[base + 1]
    ny_f = p[base + 2]
    ny = int(ny_f)
    sx = (x - x0) * inv_dx
    sy = (y - y0) * inv_dy
    if sx <= 0.0:
        sx = 0.0
    elif sx >= nx_f - 1.0:
        sx = nx_f - 1.000000001
    if sy <= 0.0:
        sy = 0.0
    elif sy >= ny_f - 1.0:
        sy = ny_f - 1.000000001
    i = int(sx)
    j = int(sy)
    fx = sx - i
    fy = sy - j
    k = off + i * ny + j
    a = tab[IDX(k)] + fy * (tab[IDX(k + 1)] - tab[IDX(k)])
    b = tab[IDX(k + ny)] + fy * (tab[IDX(k + ny + 1)] - tab[IDX(k + ny)])
    return a + fx * (b - a)


@inline_kernel
def lookup_sliced(tab, p, table, n_rows, s_index, x0, inv_dx, y0, inv_dy, x, y):
    """Trilinear value of a table stacked as ``n_slices`` blocks of ``n_rows`` rows: bilinear
    in (x, y) within the two blocks around the fractional block index ``s_index``, then
    linear between them."""
    base = L.P_TABLES + 3 * table
    off = int(p[base])
    ny = int(p[base + 2])
    n_slices = int(p[base + 1]) // n_rows
    if s_index <= 0.0:
        s_index = 0.0
    elif s_index >= n_slices - 1:
        s_index = n_slices - 1.000000001
    js = int(s_index)
    fs = s_index - js
    sx = (x - x0) * inv_dx
    sy = (y - y0) * inv_dy
    if sx <= 0.0:
        sx = 0.0
    elif sx >= n_rows - 1:
        sx = n_rows - 1.000000001
    if sy <= 0.0:
        sy = 0.0
    elif sy >= ny - 1:
        sy = ny - 1.000000001
    i = int(sx)
    j = int(sy)
    fx = sx - i
    fy = sy - j
    out = 0.0
    for slab in range(2):
        k = off + ((js + slab) * n_rows + i) * ny + j
        a = tab[IDX(k)] + fy * (tab[IDX(k + 1)] - tab[IDX(k)])
        b = tab[IDX(k + ny)] + fy * (tab[IDX(k + ny + 1)] - tab[IDX(k + ny)])
        val = a + fx * (b - a)
        out += val * (fs if slab == 1 else 1.0 - fs)
    return out


@inline_kernel
def lookup2_row(p, table, x0, inv_dx, x):
    """The ``x`` half of a bilinear lookup of 2-D table number ``table``: (index in ``tab`` of
    the first point of the grid row below ``x``, points per row ``ny`` as an integer and as a
    float, fraction ``fx`` of the way to the next row). Lookups of one table at one ``x``
    share it (:func:`row_cell_line_y`)."""
    base = L.P_TABLES + 3 * table
    off = int(p[base])
    nx_f = p[base + 1]
    ny_f = p[base + 2]
    sx = (x - x0) * inv_dx
    if sx <= 0.0:
        sx = 0.0
    elif sx >= nx_f - 1.0:
        sx = nx_f - 1.000000001
    i = int(sx)
    fx = sx - i
    ny = int(ny_f)
    return off + i * ny, ny, ny_f, fx


@inline_kernel
def row_cell_line_y(tab, k_row, ny, ny_f, fx, y0, inv_dy, dy, y):
    """The bilinear table at the row position of :func:`lookup2_row` (``k_row``, ``ny``,
    ``ny_f``, ``fx``) as a line in ``y`` over the grid cell holding ``y`` (``dy`` = 1 /
    ``inv_dy``): returns (the line's value at ``y`` = 0, its slope d/dy, lower and upper ``y``
    of the cell). Beyond the last grid point the slope is zero (the lookup clamps). The line
    is the cell's, whatever ``y`` inside it asked: a solver that enters the cell from
    anywhere gets the same numbers."""
    sy = (y - y0) * inv_dy
    if sy >= ny_f - 1.0:
        k = k_row + ny - 1
        value = tab[IDX(k)] + fx * (tab[IDX(k + ny)] - tab[IDX(k)])
        return value, 0.0, y0 + (ny_f - 1.0) * dy, 1e300
    if sy < 0.0:
        sy = 0.0
    j = int(sy)
    k = k_row + j
    lo = tab[IDX(k)] + fx * (tab[IDX(k + ny)] - tab[IDX(k)])
    hi = tab[IDX(k + 1)] + fx * (tab[IDX(k + ny + 1)] - tab[IDX(k + 1)])
    slope = (hi - lo) * inv_dy
    y_lo = y0 + j * dy
    return lo - slope * y_lo, slope, y_lo, y_lo + dy


@inline_kernel
def sat_unit(x):
    """Clamp to [-1, 1]: the regularised sign of Coulomb friction near zero speed."""
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x


@inline_kernel
def clip(x, lo, hi):
    """``x`` limited to [lo, hi]."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x
