"""Non-reflecting far-field boundary: Lysmer-Kuhlemeyer (1969) viscous dashpots on outer faces.

A plane wave meeting a boundary face at normal incidence is absorbed exactly when the face carries the
traction of the missing half-space, t = -rho (c_L v_n n + c_S v_t) (docs/physics.md section 4.2; the analogue of
Autodyn's Transmit boundary). Lumped to the nodes of every boundary face f,

    f_a = -sum_f A_a^f rho0 (c_L (v_a . n_f) n_f + c_S (v_a - (v_a . n_f) n_f)) = -C_a v_a,

with C_a = sum_f A_a^f rho0 (c_L n_f n_f^T + c_S (I - n_f n_f^T)), precomputed on the reference mesh
(the far field stays near its reference position). A corner node of two faces gets both faces'
terms. The face area is shared equally among the face's nodes, A_a^f = A_f / (nodes per face), the
same split the one-point elements make of a uniform traction (f_a = -V sigma.B_a gives each node of an
element face half (r-z) or a quarter (3D rectangle) of the face area times the traction) and the same
as the lumped mass, so a uniform normal motion sees the impedance of the continued mesh:

* r-z segment (a, b) of length ds: the ring area A_f = 2 pi ds (r_a + r_b)/2 (the
  ring area 2 pi r ds at the segment's mid radius, docs/physics.md section 4.2), A_a = A_f / 2;
* 3D quadrilateral: A_f = |d_1 x d_2| / 2 with the diagonals d_1, d_2 (exact for a plane face),
  A_a = A_f / 4.

The outward normal n_f points away from the face's element. The wave speeds are those of the reference
state of that element's material: c_B = c(rho0, e = 0) of its EOS, c_L = sqrt(c_B^2 + 4G/(3 rho0)),
c_S = sqrt(G/rho0). The dissipated power is sum_a v_a . C_a v_a >= 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from hvisph.fem.mesh_state import FEMesh
from hvisph.materials.eos import pressure_soundspeed
from hvisph.materials.layout import RHO0, SHEAR_MODULUS

#: default dashpot face sets of the far-field meshes of hvisph.fem.mesh
FAR_FACES = {"rz": ("outer", "back"), "3d": ("outer_x", "outer_y", "back")}


@dataclass(frozen=True)
class Dashpots:
    """Nodal dashpots: force ``-coeff[k] @ v[nodes[k]]`` on node ``nodes[k]`` (unique, sorted)."""

    nodes: np.ndarray     # (nd,) int64
    coeff: np.ndarray     # (nd, dim, dim) symmetric positive semi-definite damping matrices (N s/m)


def _wave_speeds(table: np.ndarray, mat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rho0, c_L, c_S of the reference state of the material rows ``mat`` (module doc)."""
    rows = np.unique(mat)
    c_b_row = np.zeros(table.shape[0])
    for m in rows:
        c_b_row[m] = pressure_soundspeed(table[m, RHO0], 0.0, table[m])[1]
    rho0 = table[mat, RHO0]
    g = table[mat, SHEAR_MODULUS]
    return rho0, np.sqrt(c_b_row[mat] ** 2 + 4.0 * g / (3.0 * rho0)), np.sqrt(g / rho0)


def _rz_face_terms(X, faces):
    """Face areas (nf,) and unnormalised in-plane normals (nf, 2) of r-z segments."""
    xa, xb = X[faces[:, 0]], X[faces[:, 1]]
    t = xb - xa
    ds = np.linalg.norm(t, axis=1)
    return math.pi * ds * (xa[:, 1] + xb[:, 1]), np.stack([t[:, 1], -t[:, 0]], axis=1)


def _quad_face_terms(X, faces):
    """Face areas (nf,) and unnormalised normals (nf, 3) of quadrilateral faces."""
    xn = X[faces]
    normal = np.cross(xn[:, 2] - xn[:, 0], xn[:, 3] - xn[:, 1])
    return 0.5 * np.linalg.norm(normal, axis=1), normal


def build_dashpots(mesh: FEMesh, table: np.ndarray, face_sets: tuple[str, ...] | None = None) -> Dashpots:
    """Dashpots on the named boundary face sets of ``mesh`` (default: FAR_FACES of its geometry)."""
    names = FAR_FACES[mesh.geometry] if face_sets is None else tuple(face_sets)
    dim = mesh.dim
    coeff = np.zeros((mesh.n_nodes, dim, dim))
    for name in names:
        if name not in mesh.faces:
            raise ValueError(f"dashpot face set {name!r} is not a face set of the mesh "
                             f"(has: {', '.join(sorted(mesh.faces))})")
        faces, owner = mesh.faces[name], mesh.face_elements[name]
        if faces.shape[0] == 0:
            continue
        X = mesh.X
        areas, normal = (_rz_face_terms if mesh.geometry == "rz" else _quad_face_terms)(X, faces)
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        away = X[faces].mean(axis=1) - X[mesh.elements[owner]].mean(axis=1)
        normal *= np.sign(np.einsum("fi,fi->f", normal, away))[:, None]
        rho0, c_l, c_s = _wave_speeds(table, mesh.elem_mat[owner])
        nn = np.einsum("fi,fj->fij", normal, normal)
        per_area = rho0[:, None, None] * (c_l[:, None, None] * nn
                                          + c_s[:, None, None] * (np.eye(dim)[None] - nn))
        share = (areas / faces.shape[1])[:, None, None] * per_area
        for a in range(faces.shape[1]):
            np.add.at(coeff, faces[:, a], share)
    nodes = np.flatnonzero(np.abs(coeff).sum(axis=(1, 2)) > 0.0)
    return Dashpots(nodes=nodes.astype(np.int64), coeff=np.ascontiguousarray(coeff[nodes]))


@njit(cache=True, parallel=True)
def _dashpot_kernel(v, nodes, coeff, force, power):
    dim = v.shape[1]
    for k in prange(nodes.shape[0]):
        n = nodes[k]
        pk = 0.0
        for i in range(dim):
            fi = 0.0
            for j in range(dim):
                fi -= coeff[k, i, j] * v[n, j]
            force[n, i] += fi
            pk -= fi * v[n, i]
        power[k] = pk


def add_dashpot_forces(dashpots: Dashpots, v: np.ndarray, force: np.ndarray) -> float:
    """Add the dashpot forces of the velocities ``v`` to ``force`` (in place); return the absorbed
    power sum_a v_a . C_a v_a (W)."""
    power = np.empty(dashpots.nodes.shape[0])
    _dashpot_kernel(v, dashpots.nodes, dashpots.coeff, force, power)
    return float(power.sum())


@njit(cache=True)
def _implicit_kick_kernel(v, mass, nodes, coeff, half_dt):
    """Per dashpot node: v <- (m I + half_dt C)^-1 m v (2x2 or 3x3, by cofactors); returns sum v.C v."""
    dim = v.shape[1]
    work = 0.0
    for k in range(nodes.shape[0]):
        n = nodes[k]
        m = mass[n]
        c = coeff[k]
        if dim == 2:
            a00, a01 = m + half_dt * c[0, 0], half_dt * c[0, 1]
            a10, a11 = half_dt * c[1, 0], m + half_dt * c[1, 1]
            b0, b1 = m * v[n, 0], m * v[n, 1]
            det = a00 * a11 - a01 * a10
            x0 = (a11 * b0 - a01 * b1) / det
            x1 = (a00 * b1 - a10 * b0) / det
            v[n, 0], v[n, 1] = x0, x1
            work += x0 * (c[0, 0] * x0 + c[0, 1] * x1) + x1 * (c[1, 0] * x0 + c[1, 1] * x1)
        else:
            a00, a01, a02 = m + half_dt * c[0, 0], half_dt * c[0, 1], half_dt * c[0, 2]
            a10, a11, a12 = half_dt * c[1, 0], m + half_dt * c[1, 1], half_dt * c[1, 2]
            a20, a21, a22 = half_dt * c[2, 0], half_dt * c[2, 1], m + half_dt * c[2, 2]
            b0, b1, b2 = m * v[n, 0], m * v[n, 1], m * v[n, 2]
            c00 = a11 * a22 - a12 * a21
            c01 = a12 * a20 - a10 * a22
            c02 = a10 * a21 - a11 * a20
            det = a00 * c00 + a01 * c01 + a02 * c02
            x0 = (c00 * b0 + (a02 * a21 - a01 * a22) * b1 + (a01 * a12 - a02 * a11) * b2) / det
            x1 = (c01 * b0 + (a00 * a22 - a02 * a20) * b1 + (a02 * a10 - a00 * a12) * b2) / det
            x2 = (c02 * b0 + (a01 * a20 - a00 * a21) * b1 + (a00 * a11 - a01 * a10) * b2) / det
            v[n, 0], v[n, 1], v[n, 2] = x0, x1, x2
            work += (x0 * (c[0, 0] * x0 + c[0, 1] * x1 + c[0, 2] * x2)
                     + x1 * (c[1, 0] * x0 + c[1, 1] * x1 + c[1, 2] * x2)
                     + x2 * (c[2, 0] * x0 + c[2, 1] * x1 + c[2, 2] * x2))
    return work


def implicit_dashpot_kick(dashpots: Dashpots, mass: np.ndarray, v: np.ndarray, half_dt: float) -> float:
    """The dashpots' part of a half kick, taken at the new velocity (implicit, unconditionally stable):
    (M + half_dt C) v_new = M v per dashpot node, ``v`` (nn, dim) updated in place (``mass`` (nn,) the
    lumped nodal masses). Returns the work half_dt v_new . C v_new the dashpots absorb in it (J)."""
    return half_dt * _implicit_kick_kernel(v, mass, dashpots.nodes, dashpots.coeff, half_dt)
