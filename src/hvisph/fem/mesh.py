"""Structured FE meshes: blocks, and the graded far field around an SPH core (r-z and 3D).

The far field is the wall minus the SPH core, a tensor-product grid with the core cells removed:

* r-z: wall 0 <= r <= wall_radius between z_front and z_back; core 0 <= r <= core_radius,
  depth core_depth from z_front towards z_back. The FE region is L-shaped (an annulus when the core
  goes through the wall).
* 3D (symmetry planes x = 0 and y = 0): wall 0 <= x <= wall_half_x, 0 <= y <= wall_half_y; core
  box 0 <= x <= core_half_x, 0 <= y <= core_half_y, the same depth convention along z.

Interface nodes. The SPH lattice (hvisph.geometry.fill) puts particles at (k + 1/2) dx off the axis
/ symmetry planes and the axial layers at (j + 1/2) dx from the body's lattice face, so the core's
lattice faces are at whole multiples of dx. ``interface`` chooses where the FE boundary runs:

* ``"faces"`` (default): on the core's lattice faces. Interface node coordinates are k dx (measured
  from the axis / symmetry planes and from z_front along the depth), i.e. the particle lattice
  shifted by dx/2; every element along the interface is dx wide and the FE region does not overlap the
  particles' cells. Boundary particles that the join places on these nodes sit dx/2 outside the
  outermost real particles, staggered by dx/2 along the interface.
* ``"particles"``: through the centres of the outermost particle layers, at r = core_radius - dx/2
  and at depth core_depth - dx/2; interface node coordinates are (k + 1/2) dx, so every interface
  node coincides with a particle (a particle and its node can then move as one; the join of
  docs/physics.md section 4 uses ``"faces"``), and the FE overlaps the outermost half cell of the core.
  The node columns / rows inside the core's span are then 0, dx/2, 3dx/2, ... : the element next to the
  axis (or symmetry plane) and the one under the front face are dx/2 thick.

Away from the core the element size grows geometrically (:func:`graded_sizes`): the first element
beyond the interface is exactly dx, each next one ``growth`` times larger (the factor is lowered just
enough for the sizes to end exactly on the outer boundary), optionally capped at ``max_size``.

Named boundary faces (``mesh.faces``) and their node sets (``mesh.node_sets``): r-z ``front`` (z =
z_front, r beyond the core), ``back``, ``outer`` (r = wall_radius), ``axis`` (r = 0), ``interface``;
3D ``front``, ``back``, ``outer_x``, ``outer_y``, ``sym_x`` (x = 0), ``sym_y`` (y = 0), ``interface``.
Structured blocks (:func:`block_mesh_rz`, :func:`block_mesh_3d`) name their faces ``z_min``,
``z_max``, ``r_min``, ``r_max`` (r-z) and ``x_min`` ... ``z_max`` (3D).

Half models (oblique and yawed impacts, symmetry plane y = 0 only): :func:`mirror_mesh_x` reflects a
3D mesh in x >= 0 across x = 0 and merges it with itself; :func:`far_field_mesh_3d_half` is the quarter
far field mirrored, wall -wall_half_x <= x <= wall_half_x, core -core_half_x <= x <= core_half_x, with
the face sets of the quarter less ``sym_x`` (``outer_x`` then holds the faces at x = +-wall_half_x).
"""

from __future__ import annotations

import math

import numpy as np

from hvisph.fem.mesh_state import FEMesh

INTERFACE_MODES = ("faces", "particles")
_QUAD_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
_HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
_REL_TOL = 1e-9


def _require_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def graded_sizes(first: float, length: float, growth: float, max_size: float | None = None) -> np.ndarray:
    """Element sizes s_k = first g^k (capped at ``max_size``) that add up to ``length`` exactly.

    n is the smallest count with sum_k first growth^k >= length; g <= growth is then the factor for
    which the n sizes add up to ``length`` (bisection), so the first size is exactly ``first`` and the
    ratio of neighbours is g (or 1 once capped). ``length`` = 0 gives no element; 0 < length <= first
    gives the single size ``length``.
    """
    _require_positive("first element size", first)
    if not (math.isfinite(growth) and growth >= 1.0):
        raise ValueError(f"growth factor must be >= 1, got {growth!r}")
    cap = math.inf if max_size is None else float(max_size)
    if cap < first:
        raise ValueError(f"max_size must be >= the first element size {first}, got {max_size!r}")
    if length < 0.0:
        raise ValueError(f"graded length must be >= 0, got {length!r}")
    if length <= first * _REL_TOL:
        return np.zeros(0)
    if length <= first * (1.0 + _REL_TOL):
        return np.array([length])

    def sizes(g: float, n: int) -> np.ndarray:
        return np.minimum(first * g ** np.arange(n), cap)

    n = 1
    while sizes(growth, n).sum() < length * (1.0 - _REL_TOL):
        n += 1
    lo, hi = 1e-6, growth
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if sizes(mid, n).sum() < length:
            lo = mid
        else:
            hi = mid
    return sizes(hi, n)


def _lattice_count(name: str, extent: float, dx: float) -> int:
    k = round(extent / dx)
    if k < 1 or abs(k * dx - extent) > 1e-6 * dx:
        raise ValueError(f"{name} = {extent!r} m must be a whole number (>= 1) of SPH spacings dx = {dx!r} m")
    return k


def _axis_nodes(name: str, dx: float, core: float, total: float, growth: float, max_size, interface: str):
    """Node coordinates 0 ... total along a lateral (or depth) axis and the interface coordinate."""
    k = _lattice_count(name, core, dx)
    if total < core - 1e-9 * dx:
        raise ValueError(f"the wall extent along {name} ({total!r} m) must be >= the core extent {core!r} m")
    if interface == "faces":
        inner = np.arange(k + 1) * dx
    else:
        inner = np.concatenate([[0.0], (np.arange(k) + 0.5) * dx])
    c_if = inner[-1]
    outer = c_if + np.cumsum(graded_sizes(dx, max(total - c_if, 0.0), growth, max_size))
    if outer.size:
        outer[-1] = total
    return np.concatenate([inner, outer]), c_if


def _boundary_faces(elements: np.ndarray, local_faces: np.ndarray):
    """Faces appearing in exactly one element: (face nodes (nf, k), owning element (nf,))."""
    ne = elements.shape[0]
    nf_local, k = local_faces.shape
    faces = elements[:, local_faces].reshape(ne * nf_local, k)
    owner = np.repeat(np.arange(ne), nf_local)
    key = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    return faces[once], owner[once]


def _tensor_mesh(geometry: str, axes: list[np.ndarray], removed, bound_names: list[tuple[str, str]],
                 material: int) -> FEMesh:
    """Tensor grid of the ascending node coordinates ``axes`` (storage order) minus the cells whose
    centres satisfy ``removed(centres)``; boundary faces named by the grid bounds, the rest "interface"."""
    axes = [np.asarray(a, dtype=np.float64) for a in axes]
    for a in axes:
        if a.size < 2 or np.any(np.diff(a) <= 0.0):
            raise ValueError("mesh node coordinates must be strictly increasing, with at least 2 per axis")
    shape = tuple(a.size for a in axes)
    grids = np.meshgrid(*axes, indexing="ij")
    X = np.stack([g.ravel() for g in grids], axis=1)
    idx = np.arange(X.shape[0]).reshape(shape)
    if geometry == "rz":
        # axes = (z, r); corners counter-clockwise in the (r, z) plane
        n0 = idx[:-1, :-1]
        corners = [n0, idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]]
        local_faces = _QUAD_EDGES
    else:
        c = [idx[:-1, :-1, :-1], idx[1:, :-1, :-1], idx[1:, 1:, :-1], idx[:-1, 1:, :-1]]
        up = [idx[:-1, :-1, 1:], idx[1:, :-1, 1:], idx[1:, 1:, 1:], idx[:-1, 1:, 1:]]
        corners = c + up
        local_faces = _HEX_FACES
    elements = np.stack([cn.ravel() for cn in corners], axis=1).astype(np.int64)
    centres = X[elements].mean(axis=1)
    keep = ~removed(centres)
    if not keep.any():
        raise ValueError("the FE region is empty: the core covers the whole wall")
    elements = elements[keep]
    used = np.unique(elements)
    renumber = np.full(X.shape[0], -1, dtype=np.int64)
    renumber[used] = np.arange(used.size)
    X = X[used]
    elements = renumber[elements]
    faces, owner = _boundary_faces(elements, local_faces)
    named = np.zeros(faces.shape[0], dtype=bool)
    face_sets, face_elems = {}, {}
    for d, (lo_name, hi_name) in enumerate(bound_names):
        for bound, name in ((axes[d][0], lo_name), (axes[d][-1], hi_name)):
            tol = 1e-9 * (axes[d][-1] - axes[d][0])
            on = np.all(np.abs(X[faces, d] - bound) <= tol, axis=1)
            face_sets[name], face_elems[name] = faces[on], owner[on]
            named |= on
    face_sets["interface"], face_elems["interface"] = faces[~named], owner[~named]
    node_sets = {name: np.unique(f) for name, f in face_sets.items()}
    return FEMesh(geometry=geometry, X=X, elements=elements,
                  elem_mat=np.full(elements.shape[0], material, dtype=np.int32),
                  faces=face_sets, face_elements=face_elems, node_sets=node_sets)


def block_mesh_rz(z_nodes, r_nodes, material: int = 0) -> FEMesh:
    """Full structured r-z mesh on the node coordinates ``z_nodes`` x ``r_nodes`` (each increasing)."""
    if np.min(r_nodes) < 0.0:
        raise ValueError(f"r-z mesh: r node coordinates must be >= 0, got min {np.min(r_nodes)!r}")
    return _tensor_mesh("rz", [z_nodes, r_nodes], lambda c: np.zeros(c.shape[0], bool),
                        [("z_min", "z_max"), ("r_min", "r_max")], material)


def block_mesh_3d(x_nodes, y_nodes, z_nodes, material: int = 0) -> FEMesh:
    """Full structured hexahedral mesh on the node coordinates ``x_nodes`` x ``y_nodes`` x ``z_nodes``."""
    return _tensor_mesh("3d", [x_nodes, y_nodes, z_nodes], lambda c: np.zeros(c.shape[0], bool),
                        [("x_min", "x_max"), ("y_min", "y_max"), ("z_min", "z_max")], material)


def _depth_nodes(dx, core_depth, z_front, z_back, growth, max_size, interface):
    """Ascending z node coordinates and the depth interval of the core cells (as a removal test)."""
    thickness = abs(z_back - z_front)
    _require_positive("wall thickness |z_back - z_front|", thickness)
    d, d_if = _axis_nodes("core_depth", dx, core_depth, thickness, growth, max_size, interface)
    sign = 1.0 if z_back > z_front else -1.0
    z = np.sort(z_front + sign * d)

    def in_core_depth(zc):
        return (zc - z_front) * sign < d_if

    return z, in_core_depth


def _check_interface(interface: str) -> None:
    if interface not in INTERFACE_MODES:
        raise ValueError(f"interface must be one of {INTERFACE_MODES}, got {interface!r}")


def far_field_mesh_rz(dx: float, core_radius: float, core_depth: float, wall_radius: float,
                      z_front: float, z_back: float, growth: float = 1.1, max_size: float | None = None,
                      interface: str = "faces", material: int = 0) -> FEMesh:
    """Graded r-z far field: the wall (0 <= r <= wall_radius, z between z_front and z_back) minus the
    SPH core (r <= core_radius, depth core_depth from z_front). See the module doc for ``interface``.
    core_radius and core_depth must be whole multiples of dx."""
    _require_positive("dx", dx)
    _check_interface(interface)
    r, r_if = _axis_nodes("core_radius", dx, core_radius, wall_radius, growth, max_size, interface)
    z, in_depth = _depth_nodes(dx, core_depth, z_front, z_back, growth, max_size, interface)
    lo, hi = ("front", "back") if z_back > z_front else ("back", "front")
    return _tensor_mesh("rz", [z, r], lambda c: in_depth(c[:, 0]) & (c[:, 1] < r_if),
                        [(lo, hi), ("axis", "outer")], material)


def far_field_mesh_3d(dx: float, core_half_x: float, core_half_y: float, core_depth: float,
                      wall_half_x: float, wall_half_y: float, z_front: float, z_back: float,
                      growth: float = 1.1, max_size: float | None = None, interface: str = "faces",
                      material: int = 0) -> FEMesh:
    """Graded 3D far field on the quarter x, y >= 0 (symmetry planes x = 0, y = 0): the wall box minus
    the SPH core box (module doc). core_half_x, core_half_y, core_depth must be whole multiples of dx."""
    _require_positive("dx", dx)
    _check_interface(interface)
    x, x_if = _axis_nodes("core_half_x", dx, core_half_x, wall_half_x, growth, max_size, interface)
    y, y_if = _axis_nodes("core_half_y", dx, core_half_y, wall_half_y, growth, max_size, interface)
    z, in_depth = _depth_nodes(dx, core_depth, z_front, z_back, growth, max_size, interface)
    lo, hi = ("front", "back") if z_back > z_front else ("back", "front")
    return _tensor_mesh("3d", [x, y, z],
                        lambda c: in_depth(c[:, 2]) & (c[:, 0] < x_if) & (c[:, 1] < y_if),
                        [("sym_x", "outer_x"), ("sym_y", "outer_y"), (lo, hi)], material)


_HEX_MIRROR_XI = np.array([1, 0, 3, 2, 5, 4, 7, 6])   # swap the xi = -1 / +1 node of every pair
_MIRROR_PLANE_TOL = 1e-9                             # of the mesh's extent: nodes this close are on x = 0


def mirror_mesh_x(mesh: FEMesh) -> FEMesh:
    """The 3D mesh ``mesh`` (in x >= 0) together with its mirror image across the plane x = 0.

    Reflection x -> -x. Nodes on the plane (|x| <= 1e-9 of the mesh's x extent, set to x = 0 exactly)
    are shared; node i keeps its index, the mirror of the off-plane node i gets index nn + (its rank
    among the off-plane nodes). The reflection reverses the handedness of every element, so a mirrored
    hexahedron lists its nodes with the xi = -1 / +1 pairs swapped (local order 1,0,3,2,5,4,7,6),
    which restores the reference-cube numbering and a positive volume (the reflection in reference
    space undoes the one in physical space). A mirrored boundary face reverses its node cycle
    (a, b, c, d) -> (a, d, c, b), so the diagonal cross product (x_c - x_a) x (x_d - x_b) of
    :mod:`hvisph.fem.nonreflecting` still points out of its element (element index + ne).

    Face sets keep their names and hold the faces of both halves; faces lying in the plane x = 0 are
    dropped (they are now inside the mesh, shared by an element and its mirror). A face set that
    consisted of such faces only -- ``sym_x`` -- is removed with its node set, and so is any ``sym_x``
    node set. Every other node set is the union of its nodes and their mirrors (so ``interface``
    includes both halves). ``elem_mat`` is copied to the mirrored elements.
    """
    if mesh.geometry != "3d":
        raise ValueError(f"mirror_mesh_x needs a '3d' mesh, got geometry {mesh.geometry!r}")
    x = mesh.X[:, 0]
    extent = float(np.max(np.abs(mesh.X.max(axis=0) - mesh.X.min(axis=0))))
    tol = _MIRROR_PLANE_TOL * extent
    if not x.min() >= -tol:
        raise ValueError(f"mirror_mesh_x: the mesh must lie in x >= 0, got min x = {x.min()!r} m")
    on_plane = np.abs(x) <= tol
    nn, ne = mesh.n_nodes, mesh.n_elements
    image = np.arange(nn, dtype=np.int64)
    off = np.flatnonzero(~on_plane)
    image[off] = nn + np.arange(off.size)
    X0 = mesh.X.astype(np.float64).copy()
    X0[on_plane, 0] = 0.0
    X_image = X0[off].copy()
    X_image[:, 0] *= -1.0
    elements = np.concatenate([mesh.elements, image[mesh.elements][:, _HEX_MIRROR_XI]]).astype(np.int64)
    faces, face_elements = {}, {}
    for name, f in mesh.faces.items():
        owner = mesh.face_elements[name]
        inside = on_plane[f].all(axis=1)
        if name == "sym_x" or (f.shape[0] > 0 and inside.all()):
            continue
        f, owner = f[~inside], owner[~inside]
        faces[name] = np.concatenate([f, image[f][:, [0, 3, 2, 1]]]).astype(np.int64)
        face_elements[name] = np.concatenate([owner, owner + ne]).astype(np.int64)
    node_sets = {name: np.union1d(nodes, image[nodes]).astype(np.int64)
                 for name, nodes in mesh.node_sets.items()
                 if name != "sym_x" and (name in faces or name not in mesh.faces)}
    return FEMesh(geometry="3d", X=np.concatenate([X0, X_image]), elements=elements,
                  elem_mat=np.concatenate([mesh.elem_mat, mesh.elem_mat]).astype(np.int32),
                  faces=faces, face_elements=face_elements, node_sets=node_sets)


def far_field_mesh_3d_half(dx: float, core_half_x: float, core_half_y: float, core_depth: float,
                           wall_half_x: float, wall_half_y: float, z_front: float, z_back: float,
                           growth: float = 1.1, max_size: float | None = None, interface: str = "faces",
                           material: int = 0) -> FEMesh:
    """Graded 3D far field on the half y >= 0 (symmetry plane y = 0 only): the wall box
    |x| <= wall_half_x, 0 <= y <= wall_half_y minus the SPH core box |x| <= core_half_x,
    0 <= y <= core_half_y (same depth convention), i.e. :func:`far_field_mesh_3d` mirrored by
    :func:`mirror_mesh_x`. Face sets front, back, outer_x (both x sides), outer_y, sym_y, interface."""
    return mirror_mesh_x(far_field_mesh_3d(dx, core_half_x, core_half_y, core_depth, wall_half_x,
                                           wall_half_y, z_front, z_back, growth, max_size, interface,
                                           material))
