"""Geometry and kinematics of a sphere pair (PHYSICS.md section 1).

Scalar pure-Python versions are used on the engines' per-step path, where numpy calls on
3-element arrays cost more than an engine step; :func:`pair_kinematics_batch` is the
vectorised form for many pairs at once.
"""
from __future__ import annotations

import math

import numpy as np


def reduced_radius(Ri, Rj):
    """a = Ri Rj / (Ri + Rj) (m); equal spheres a = R/2."""
    return Ri * Rj / (Ri + Rj)


def reduced_mass(Mi, Mj):
    """m = Mi Mj / (Mi + Mj) (kg); equal spheres m = M/2."""
    return Mi * Mj / (Mi + Mj)


def pair_kinematics(ri, rj, ui, uj, wi, wj, Ri, Rj):
    """Gap, normal and relative motion of spheres i and j (3-sequences, SI).

    Returns (x, n, v_n, u_t):
    x   = |rj - ri| - Ri - Rj, the surface gap (m, negative when overlapping);
    n   = (rj - ri)/|rj - ri|, unit normal from i to j;
    v_n = -(uj - ui).n, approach speed (m/s, positive while closing);
    u_t = tangential velocity of j's contact point relative to i's (m/s, 3-tuple), with the
          contact points at ri + Ri n and rj - Rj n: u_t = g - (g.n) n,
          g = (uj + wj x (-Rj n)) - (ui + wi x (Ri n)).
    """
    dx, dy, dz = rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    nx, ny, nz = dx / dist, dy / dist, dz / dist
    # contact point velocities: u + w x (r_c - r)
    ci = (Ri * nx, Ri * ny, Ri * nz)
    cj = (-Rj * nx, -Rj * ny, -Rj * nz)
    vi = (
        ui[0] + wi[1] * ci[2] - wi[2] * ci[1],
        ui[1] + wi[2] * ci[0] - wi[0] * ci[2],
        ui[2] + wi[0] * ci[1] - wi[1] * ci[0],
    )
    vj = (
        uj[0] + wj[1] * cj[2] - wj[2] * cj[1],
        uj[1] + wj[2] * cj[0] - wj[0] * cj[2],
        uj[2] + wj[0] * cj[1] - wj[1] * cj[0],
    )
    gx, gy, gz = vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]
    gn = gx * nx + gy * ny + gz * nz
    v_n = -((uj[0] - ui[0]) * nx + (uj[1] - ui[1]) * ny + (uj[2] - ui[2]) * nz)
    u_t = (gx - gn * nx, gy - gn * ny, gz - gn * nz)
    return dist - Ri - Rj, (nx, ny, nz), v_n, u_t


def pair_kinematics_batch(ri, rj, ui, uj, wi, wj, Ri, Rj):
    """Vectorised :func:`pair_kinematics` over arrays of shape (P, 3); returns arrays."""
    d = rj - ri
    dist = np.linalg.norm(d, axis=-1)
    n = d / dist[..., None]
    Ri = np.asarray(Ri, dtype=float)[..., None]
    Rj = np.asarray(Rj, dtype=float)[..., None]
    vi = ui + np.cross(wi, Ri * n)
    vj = uj + np.cross(wj, -Rj * n)
    g = vj - vi
    gn = np.sum(g * n, axis=-1)
    v_n = -np.sum((uj - ui) * n, axis=-1)
    u_t = g - gn[..., None] * n
    return dist - Ri[..., 0] - Rj[..., 0], n, v_n, u_t
