"""Orthographic ray casting of small CSG models (numpy only).

A model is a union of *solids*; a solid is the intersection of convex
primitives (unit sphere, unit cylinder, box, half-spaces) placed by an affine
map, minus optional convex "holes".  One ray per pixel along +z gives, for
every pixel, the first hit: depth, surface normal, the hit point in the
object's own frame (for textures that stick to the object across views) and
which solid was hit (its material).  This is enough for arches, wedges,
half-cylinders, mugs and bowls as well as produce built from ellipsoids.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

INF = np.inf


@dataclass(frozen=True)
class Primitive:
    """A convex primitive: ``kind`` in {sphere, cylinder, box, planes}.

    Canonical shapes: sphere |p|<=1; cylinder x^2+y^2<=1, |z|<=1; box
    |x|,|y|,|z|<=1; planes: the set n_i . p <= d_i (rows of ``planes`` are
    (nx, ny, nz, d)).  ``axes`` (3x3, columns = semi-axes in mm) and ``center``
    place it in the object frame: p_obj = center + axes @ p_canon.
    """

    kind: str
    axes: np.ndarray
    center: np.ndarray
    planes: np.ndarray | None = None


@dataclass(frozen=True)
class Solid:
    parts: tuple[Primitive, ...]
    material: str
    holes: tuple[tuple[Primitive, ...], ...] = field(default_factory=tuple)


def ellipsoid(center, radii, rot=None) -> Primitive:
    return _placed("sphere", center, radii, rot)


def cylinder(center, radius_x, radius_y, half_len, rot=None) -> Primitive:
    return _placed("cylinder", center, (radius_x, radius_y, half_len), rot)


def box(center, half_sizes, rot=None) -> Primitive:
    return _placed("box", center, half_sizes, rot)


def halfspace(normal, offset) -> Primitive:
    """The half-space normal . p <= offset, directly in the object frame."""
    n = np.asarray(normal, float)
    row = np.concatenate([n / np.linalg.norm(n), [offset / np.linalg.norm(n)]])
    return Primitive("planes", np.eye(3), np.zeros(3), row[None, :])


def _placed(kind, center, radii, rot) -> Primitive:
    rot = np.eye(3) if rot is None else np.asarray(rot, float)
    return Primitive(kind, rot @ np.diag(np.asarray(radii, float)), np.asarray(center, float))


def rotation(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


_BOX_PLANES = np.array(
    [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]],
    float,
)


def _interval(prim: Primitive, origin: np.ndarray, direction: np.ndarray):
    """Entry/exit parameters of rays ``origin + t*direction`` (object frame,
    ``origin`` N x 3, one shared ``direction``) and canonical normals there."""
    inv = np.linalg.inv(prim.axes)
    o = (origin - prim.center) @ inv.T
    d = inv @ direction
    n_rays = len(o)
    if prim.kind == "sphere":
        t0, t1, n0, n1 = _quadric(o, d, np.array([1.0, 1.0, 1.0]))
    elif prim.kind == "cylinder":
        t0, t1, n0, n1 = _quadric(o, d, np.array([1.0, 1.0, 0.0]))
        c0, c1, m0, m1 = _slabs(o, d, _BOX_PLANES[4:])
        t0, t1, n0, n1 = _intersect((t0, t1, n0, n1), (c0, c1, m0, m1))
    else:
        planes = _BOX_PLANES if prim.kind == "box" else prim.planes
        t0, t1, n0, n1 = _slabs(o, d, planes)
    # canonical normals -> object frame (inverse transpose of the placement)
    n0 = _normalize(n0 @ inv)
    n1 = _normalize(n1 @ inv)
    assert len(t0) == n_rays
    return t0, t1, n0, n1


def _quadric(o, d, w):
    """Ray vs sum(w * p^2) <= 1 (w=1,1,1 sphere; 1,1,0 infinite cylinder)."""
    a = np.sum(w * d * d)
    b = 2 * np.sum(w * o * d, axis=1)
    c = np.sum(w * o * o, axis=1) - 1
    n = len(o)
    if a < 1e-12:  # ray parallel to the cylinder axis
        inside = c <= 0
        t0 = np.where(inside, -INF, INF)
        t1 = np.where(inside, INF, -INF)
        zero = np.zeros((n, 3))
        return t0, t1, zero, zero
    disc = b * b - 4 * a * c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0))
    t0 = np.where(ok, (-b - sq) / (2 * a), INF)
    t1 = np.where(ok, (-b + sq) / (2 * a), -INF)
    n0 = np.zeros((n, 3))
    n1 = np.zeros((n, 3))
    n0[ok] = (o[ok] + t0[ok, None] * d) * w
    n1[ok] = (o[ok] + t1[ok, None] * d) * w
    return t0, t1, n0, n1


def _slabs(o, d, planes):
    """Ray vs a convex polyhedron given as half-spaces n . p <= off."""
    n = len(o)
    t0 = np.full(n, -INF)
    t1 = np.full(n, INF)
    n0 = np.zeros((n, 3))
    n1 = np.zeros((n, 3))
    for row in planes:
        nrm, off = row[:3], row[3]
        denom = nrm @ d
        num = off - o @ nrm
        if abs(denom) < 1e-12:
            outside = num < 0
            t0[outside] = INF
            t1[outside] = -INF
            continue
        t = num / denom
        if denom < 0:  # entering through this plane
            upd = t > t0
            t0 = np.where(upd, t, t0)
            n0[upd] = nrm
        else:
            upd = t < t1
            t1 = np.where(upd, t, t1)
            n1[upd] = nrm
    return t0, t1, n0, n1


def _intersect(a, b):
    t0 = np.maximum(a[0], b[0])
    t1 = np.minimum(a[1], b[1])
    n0 = np.where((a[0] >= b[0])[:, None], a[2], b[2])
    n1 = np.where((a[1] <= b[1])[:, None], a[3], b[3])
    return t0, t1, n0, n1


def _normalize(v):
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(length > 0, length, 1)


def _bound(solid: Solid) -> tuple[np.ndarray, float] | None:
    """A bounding sphere of a solid (None if it is made of half-spaces only)."""
    best = None
    for prim in solid.parts:
        if prim.kind == "planes":
            continue
        radius = (
            float(np.linalg.norm(prim.axes, axis=0).sum())
            if prim.kind == "box"
            else float(np.linalg.norm(prim.axes, axis=0).max() * (1.5 if prim.kind == "cylinder" else 1.0))
        )
        if best is None or radius < best[1]:
            best = (prim.center, radius)
    return best


def reach(solids: list[Solid], fallback: float) -> float:
    """A radius around the object origin that contains every solid."""
    out = 0.0
    for solid in solids:
        bound = _bound(solid)
        out = max(out, fallback if bound is None else float(np.linalg.norm(bound[0]) + bound[1]))
    return out


def _cull(solid: Solid, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Indices of the rays that pass within the solid's bounding sphere."""
    bound = _bound(solid)
    if bound is None:
        return np.arange(len(origin))
    rel = origin - bound[0]
    along = rel @ direction
    dist2 = np.einsum("ij,ij->i", rel, rel) - along**2
    return np.flatnonzero(dist2 <= bound[1] ** 2)


def _solid_interval(parts, origin, direction):
    iv = _interval(parts[0], origin, direction)
    for prim in parts[1:]:
        iv = _intersect(iv, _interval(prim, origin, direction))
    return iv


def cast(solids: list[Solid], origin: np.ndarray, direction: np.ndarray):
    """First hit of each ray on the union of ``solids``.

    Returns (t, normal, solid_index); t = inf and index -1 where nothing is hit.
    Normals are outward, in the object frame.  ``direction`` must be a unit
    vector (then t is the distance along the ray).
    """
    n = len(origin)
    best_t = np.full(n, INF)
    best_n = np.zeros((n, 3))
    best_i = np.full(n, -1)
    for index, solid in enumerate(solids):
        rays = _cull(solid, origin, direction)
        if not len(rays):
            continue
        o = origin[rays]
        t, t_out, nrm, _ = _solid_interval(solid.parts, o, direction)
        t = np.where(t <= t_out, t, INF)
        # subtract convex holes: a hit inside a hole moves to the hole's exit
        holes = [_solid_interval(hole, o, direction) for hole in solid.holes]
        for _ in range(2):
            for h0, h1, _, hn1 in holes:
                inside = (t >= h0) & (t < h1) & np.isfinite(t)
                t = np.where(inside, h1, t)
                nrm = np.where(inside[:, None], -hn1, nrm)
            t = np.where(t <= t_out, t, INF)
        closer = t < best_t[rays]
        sel = rays[closer]
        best_t[sel] = t[closer]
        best_n[sel] = nrm[closer]
        best_i[sel] = index
    return best_t, best_n, best_i
