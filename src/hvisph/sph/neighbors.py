"""Cell-list neighbour search, rebuilt every step.

Sources (particles and their mirror images, :mod:`hvisph.sph.ghosts`) are binned into cubic cells of edge
``cell`` = 2 h_max / reach (the largest support radius over ``reach`` = NEIGHBOUR_REACH). A cell is keyed
by its linear index ``key = ix + nx (iy + ny iz)``, so the cells of one grid row have consecutive keys
and, once the sources are sorted by key, a run of cells of a row holds one contiguous range of sources:
a particle's neighbours lie in the few row ranges that overlap the box of half-width h_i + h_max around
it (:mod:`hvisph.sph.pairs`).

The sort is a counting sort over the dense grid when the grid has at most ``DENSE_CELLS_PER_SOURCE``
cells per source (the usual case: a compact impact region), so the first source of any cell is a table
look-up. A debris cloud that spreads far would make the dense grid large; then only the occupied cells
are kept (sorted unique keys + start offsets, found by binary search), so memory stays proportional to
the sources, not to the bounding box.

Positions are (n, dim) or (n, 3) arrays; only the first ``dim`` components are read (planar and r-z
runs have a single cell layer in the third direction).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

import hvisph.threads as threads
from hvisph.sph.bundles import GridView
from hvisph.sph.ghosts import image_exists, image_signs
from hvisph.sph.kernels import SUPPORT

#: cells per support radius: edge h_max with a 5-cell stencil scans ~40% fewer candidates than edge
#: 2 h_max with 3 cells in 3D (20% less pair-loop time, bench/profile_step.py), the same in 2D
NEIGHBOUR_REACH = 2

#: largest dense grid, in cells per source, before the sparse (occupied cells only) layout is used
DENSE_CELLS_PER_SOURCE = 16


@njit(cache=True)
def _bounding_box(x, dim, n):
    """Lower and upper corners (3,) of the first ``n`` positions (zero beyond ``dim``), one pass."""
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for i in range(n):
        lo0 = min(lo0, x[i, 0])
        hi0 = max(hi0, x[i, 0])
        lo1 = min(lo1, x[i, 1])
        hi1 = max(hi1, x[i, 1])
        if dim == 3:
            lo2 = min(lo2, x[i, 2])
            hi2 = max(hi2, x[i, 2])
    if dim == 2:
        lo2 = hi2 = 0.0
    return np.array([lo0, lo1, lo2]), np.array([hi0, hi1, hi2])


@njit(cache=True, parallel=True)
def _image_keys(x, h, h_max, planes, signs, origin, dims, cell, dim, keys):
    """Cell key of every image (source i, mirror subset g) into ``keys`` (n, 2^npl); -1 where none.

    An image of i is needed where some particle j can reach it: a pair interacts out to
    SUPPORT h_ij = h_i + h_j <= h_i + h_max, and every real j is at least as far from the image as i is
    from the plane, so images within h_i + h_max of each plane are kept (``h_max`` the largest h)."""
    for i in prange(h.shape[0]):
        support = 0.5 * SUPPORT * (h[i] + h_max)
        for g in range(signs.shape[0]):
            if not image_exists(x, i, g, planes, support):
                keys[i, g] = -1
                continue
            key = 0
            stride = 1
            for a in range(dim):
                ia = int((signs[g, a] * x[i, a] - origin[a]) / cell)
                ia = min(max(ia, 0), dims[a] - 1)
                key += ia * stride
                stride *= dims[a]
            keys[i, g] = key


@njit(cache=True)
def _counting_sort(keys, start, item_src, item_img, skey):
    """Stable sort of the images by key over a dense grid; fills the start table (ncells + 1,)."""
    start[:] = 0
    n, nimg = keys.shape
    for i in range(n):
        for g in range(nimg):
            if keys[i, g] >= 0:
                start[keys[i, g] + 1] += 1
    for c in range(start.shape[0] - 1):
        start[c + 1] += start[c]
    for i in range(n):
        for g in range(nimg):
            k = keys[i, g]
            if k >= 0:
                pos = start[k]
                start[k] = pos + 1
                item_src[pos] = i
                item_img[pos] = g
                skey[pos] = k
    # the cursors now sit at the next cell's start: shift back by one cell
    for c in range(start.shape[0] - 1, 0, -1):
        start[c] = start[c - 1]
    start[0] = 0


@njit(cache=True)
def _sparse_sort(keys, item_src, item_img, skey):
    """Stable sort of the images by key keeping only occupied cells; returns (ukeys, ustart)."""
    n, nimg = keys.shape
    m = item_src.shape[0]
    flat = np.empty(m, np.int64)
    fsrc = np.empty(m, np.int64)
    fimg = np.empty(m, np.int64)
    c = 0
    for i in range(n):
        for g in range(nimg):
            if keys[i, g] >= 0:
                flat[c] = keys[i, g]
                fsrc[c] = i
                fimg[c] = g
                c += 1
    order = np.argsort(flat, kind="mergesort")
    nu = 0
    for k in range(m):
        item_src[k] = fsrc[order[k]]
        item_img[k] = fimg[order[k]]
        skey[k] = flat[order[k]]
        if k == 0 or skey[k] != skey[k - 1]:
            nu += 1
    ukeys = np.empty(nu, np.int64)
    ustart = np.empty(nu + 1, np.int64)
    u = -1
    for k in range(m):
        if k == 0 or skey[k] != skey[k - 1]:
            u += 1
            ukeys[u] = skey[k]
            ustart[u] = k
    ustart[nu] = m
    return ukeys, ustart


@njit(cache=True)
def _real_positions(item_src, item_img, n_eval, out):
    """Sorted positions of the real (unmirrored) images of sources 0..n_eval-1, in sorted order."""
    c = 0
    for k in range(item_src.shape[0]):
        if item_img[k] == 0 and item_src[k] < n_eval:
            out[c] = k
            c += 1


class Buffers:
    """Named work arrays kept between calls and grown on demand, so a step allocates no fresh memory
    (first-touch page faults of new arrays cost as much as a cheap pass over the data)."""

    def __init__(self):
        self._store: dict[str, np.ndarray] = {}

    def get(self, name: str, shape, dtype=np.float64) -> np.ndarray:
        """A C-contiguous array of ``shape`` (contents undefined) backed by a reused allocation."""
        shape = (int(shape),) if isinstance(shape, (int, np.integer)) else tuple(shape)
        size = math.prod(shape)
        buf = self._store.get(name)
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = np.empty(max(size, int(1.25 * size)), dtype)
            self._store[name] = buf
        return buf[:size].reshape(shape)


class CellGrid:
    """Sources and their mirror images sorted by cell (see the module docstring); rebuilt by :meth:`build`.

    After a build: ``item_src`` / ``item_img`` (source index and mirror subset of every sorted image),
    ``skey`` (its cell key), ``start`` and ``ukeys`` (first sorted image of a cell: ``start[key]`` on the
    dense grid, where ``ukeys`` is empty; else ``start[u]`` for the u-th occupied key ``ukeys[u]``),
    ``dims`` (cells per axis), ``origin`` (the grid's lower corner), ``cell`` (edge), ``h_max`` (the
    largest smoothing length of the sources), ``real_pos`` (sorted positions of the real images of the
    evaluated sources), ``signs`` (mirror signs of each subset, :func:`image_signs`).
    """

    def __init__(self, planes: np.ndarray, dim: int, reach: int = NEIGHBOUR_REACH):
        self.planes = np.asarray(planes, dtype=np.int64)
        self.dim = dim
        self.reach = reach
        self.signs = image_signs(self.planes)
        self._buf = Buffers()

    def build(self, x: np.ndarray, h: np.ndarray, n_eval: int | None = None) -> "CellGrid":
        """Bin the sources ``x`` (n, >= dim) with smoothing lengths ``h``; evaluate the first ``n_eval``."""
        n = h.shape[0]
        dim = self.dim
        self.h_max = float(h.max())
        support = SUPPORT * self.h_max
        self.cell = support / self.reach
        lo, hi = _bounding_box(x, dim, n)
        for a in self.planes:                 # mirror images lie within one support of their plane
            lo[a] = min(lo[a], -support)
            hi[a] = max(hi[a], support)
        self.origin = lo
        self.dims = np.ones(3, np.int64)
        self.dims[:dim] = ((hi[:dim] - lo[:dim]) / self.cell).astype(np.int64) + 1
        keys = self._buf.get("keys", (n, self.signs.shape[0]), np.int64)
        threads.call(_image_keys, n, threads.LIGHT_SERIAL_BELOW,
                     x, h, self.h_max, self.planes, self.signs, self.origin, self.dims, self.cell, dim, keys)
        m = int(np.count_nonzero(keys >= 0))
        self.item_src = self._buf.get("item_src", m, np.int64)
        self.item_img = self._buf.get("item_img", m, np.int64)
        self.skey = self._buf.get("skey", m, np.int64)
        ncells = float(np.prod(self.dims.astype(np.float64)))
        if ncells <= DENSE_CELLS_PER_SOURCE * m + 1024:
            self.start = self._buf.get("start", int(ncells) + 1, np.int64)
            _counting_sort(keys, self.start, self.item_src, self.item_img, self.skey)
            self.ukeys = self._buf.get("ukeys", 0, np.int64)
        else:
            self.ukeys, self.start = _sparse_sort(keys, self.item_src, self.item_img, self.skey)
        n_eval = n if n_eval is None else n_eval
        self.real_pos = self._buf.get("real_pos", n_eval, np.int64)
        _real_positions(self.item_src, self.item_img, n_eval, self.real_pos)
        return self

    def view(self) -> "GridView":
        """The sorted images as the pair loop reads them (:data:`hvisph.sph.bundles.GridView`)."""
        return GridView(self.real_pos, self.item_src, self.start, self.ukeys, self.dims, self.origin, self.cell,
                        self.h_max)

    def order(self) -> np.ndarray:
        """The evaluated sources in cell order (a permutation of them when all sources are evaluated)."""
        return self.item_src[self.real_pos]


@njit(cache=True, inline="always")
def lower_bound(a, key):
    """The first index k of the sorted array ``a`` with a[k] >= ``key`` (a.size if none): bisection, as
    ``np.searchsorted(a, key)`` (side "left")."""
    lo = 0
    hi = a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, inline="always")
def first_in_cell(start, ukeys, key):
    """Sorted position of the first image with cell key >= ``key`` (``key`` may be one past the last)."""
    if ukeys.shape[0] == 0:
        return start[key]
    return start[lower_bound(ukeys, key)]


def reorder_permutation(x: np.ndarray, h: np.ndarray, dim: int) -> np.ndarray:
    """Permutation that sorts particles by neighbour cell (the grid of :class:`CellGrid`).

    Applying it to every per-particle array (``a[:] = a[perm]``) keeps neighbours close in memory, which
    makes the pair loop cache friendly; physics does not depend on the order.
    """
    return CellGrid(np.empty(0, np.int64), dim).build(x, h).order()
