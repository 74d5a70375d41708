"""Where the profile's landmarks are: the profile point at ``s`` = the mean radius of ring i is the
one that lands on ring i in every direction (x~ = i + 1, eq. 2.1-2.2). Nothing here loads the
native engine.

The engine (``RadialLayout::fromRings``) measures each ring along ``ANGLES`` directions
``theta_a = 2 pi a / ANGLES`` from the island centre, taking the farthest crossing of the ray with
the closed ring, and averages those radii; ``ring_radii`` and ``ring_mean_radii`` do the same, so
the ticks ``landmark_ticks`` gives are where the engine reads the profile. Along a direction in
which ring i lies at r_i(theta) rather than at its mean radius R_i, the island there has the
profile's height at R_i on ring i: the profile is stretched by r_i(theta) / R_i between rings.
"""

import numpy as np

from . import sketch

#: Directions each ring is sampled along (the engine's RadialLayout::kAngles).
ANGLES = 2048

# Rays are intersected with the ring's edges in blocks of about this many (ray, edge) pairs.
_BLOCK = 1 << 21


def _closed_polygon(points):
    """The ring as the engine takes it: repeated points dropped, the closing edge implied."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) == 0:
        return p
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = ((p[1:] - p[:-1]) ** 2).sum(axis=1) > 1e-18
    p = p[keep]
    if len(p) > 1 and np.hypot(*(p[-1] - p[0])) <= 1e-9:
        p = p[:-1]
    return p


def _farthest_crossings(polygon, centre, angles):
    """Distance from *centre* to the farthest crossing of each ray ``(cos a, sin a)`` with the
    closed *polygon*; -1 where a ray does not cross it."""
    a = polygon - centre
    e = np.roll(polygon, -1, axis=0) - polygon
    out = np.full(len(angles), -1.0)
    step = max(1, _BLOCK // max(len(polygon), 1))
    for start in range(0, len(angles), step):
        theta = angles[start : start + step, None]
        dx, dy = np.cos(theta), np.sin(theta)
        denom = dx * e[:, 1] - dy * e[:, 0]
        ok = np.abs(denom) >= 1e-300
        safe = np.where(ok, denom, 1.0)
        t = (a[:, 0] * e[:, 1] - a[:, 1] * e[:, 0]) / safe
        s = (a[:, 0] * dy - a[:, 1] * dx) / safe
        hit = ok & (t > 0.0) & (s >= -1e-9) & (s <= 1.0 + 1e-9)
        out[start : start + step] = np.where(hit, t, -1.0).max(axis=1)
    return out


def ring_radii(scene, angles=ANGLES):
    """Radius [m] of each ring of a scene dict along *angles* uniform directions around the
    island centre (``atoll.sketch.scene_centre``): an array (rings, angles), direction a at
    ``2 pi a / angles`` from world X. Raises ``atoll.sketch.SketchError`` naming the layer where
    the engine would refuse the rings: a ring of fewer than 3 distinct points, the centre on or
    outside a ring, or a ring that does not enclose the previous one all the way round."""
    centre = np.asarray(sketch.scene_centre(scene), dtype=np.float64)
    theta = 2.0 * np.pi * np.arange(angles) / angles
    rings = scene["island"]["rings"]
    radii = np.zeros((len(rings), angles))
    for k, ring in enumerate(rings):
        name = ring.get("region") or sketch.RING_LAYERS[k]
        polygon = _closed_polygon(ring["points"])
        if len(polygon) < 3 or not np.isfinite(polygon).all():
            raise sketch.SketchError(f"Layer '{name}': the ring needs at least 3 distinct, finite points")
        r = _farthest_crossings(polygon, centre, theta)
        if not (r > 0.0).all():
            raise sketch.SketchError(
                f"Layer '{name}': the island centre ({centre[0]:.1f}, {centre[1]:.1f}) is not inside this ring"
            )
        if k > 0:
            inside = r <= radii[k - 1] * (1.0 + 1e-9)
            if inside.any():
                a = int(np.argmax(inside))
                where = centre + r[a] * np.array([np.cos(theta[a]), np.sin(theta[a])])
                previous = rings[k - 1].get("region") or sketch.RING_LAYERS[k - 1]
                raise sketch.SketchError(
                    f"Layer '{name}': the ring crosses or lies inside ring '{previous}' near "
                    f"({where[0]:.1f}, {where[1]:.1f}); each ring must enclose the previous one"
                )
        radii[k] = r
    return radii


def ring_mean_radii(scene):
    """The mean radius [m] of each ring of a scene dict around its centre, the angle average the
    engine maps the profile's horizontal axis with (RING_LAYERS order)."""
    return [float(r) for r in ring_radii(scene).mean(axis=1)]


def profile_heights(profile_points):
    """The profile as the engine reads it: ``(r, z)`` arrays, r measured from the first point
    outwards in the direction it is drawn (``sign``: +1 or -1), small backward wobbles dropped.
    Returns ``(r, z, sign)``."""
    p = np.asarray(profile_points, dtype=np.float64).reshape(-1, 2)
    sign = 1.0 if p[-1, 0] >= p[0, 0] else -1.0
    rs, zs = [0.0], [float(p[0, 1])]
    for s, z in p[1:]:
        r = sign * (s - p[0, 0])
        if r > rs[-1]:
            rs.append(float(r))
            zs.append(float(z))
    return np.array(rs), np.array(zs), sign


def landmark_ticks(scene, profile_direction=(1.0, 0.0), tick_height=None, profile_start=None):
    """Per ring (RING_LAYERS order), the profile point that lands on it, as a short vertical stroke
    to draw in the profile's front view.

    The profile is read along *profile_direction* (a horizontal vector, world X by default) from
    its first point, at *profile_start* (x, y) [m] (the island centre by default, where
    ``atoll.sketch.sketch_strokes`` draws it); ring i's tick stands at ``s`` = its mean radius
    R_i, at ``profile_start + s * direction`` (``-s`` for a profile drawn the other way), around
    the profile's height there (the engine's interpolation: the ends' heights beyond them).
    *tick_height* [m] defaults to 4 % of the profile's vertical extent, at least 1 m.

    Returns ``[{"region", "radius" (R_i), "height" (z at R_i), "points" (2, 3) world [m]}, ...]``.
    """
    radii = ring_mean_radii(scene)
    r, z, sign = profile_heights(scene["island"]["profile"]["points"])
    if tick_height is None:
        tick_height = max(0.04 * float(np.ptp(z)), 1.0)
    direction = np.asarray(profile_direction, dtype=np.float64)[:2]
    direction = direction / np.linalg.norm(direction)
    start = np.asarray(sketch.scene_centre(scene) if profile_start is None else profile_start, dtype=np.float64)[:2]
    ticks = []
    for k, (ring, radius) in enumerate(zip(scene["island"]["rings"], radii, strict=True)):
        height = float(np.interp(radius, r, z))
        x, y = start + sign * radius * direction
        points = np.array([[x, y, height - 0.5 * tick_height], [x, y, height + 0.5 * tick_height]])
        ticks.append(
            {"region": ring.get("region") or sketch.RING_LAYERS[k], "radius": radius, "height": height, "points": points}
        )
    return ticks
