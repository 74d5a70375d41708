"""Measures particle erosion from the data it returns, not from its report.

  PYTHONPATH=build/python .venv/bin/python scripts/erosion_audit.py [matter] [dt] [rest] [rills] [river] [tunnel]

matter: for each representation, the volume of matter in the returned terrain (sums of heights or
        densities, the divergence theorem on meshes) after a run minus after the same run with
        no particles, against the report's deposited - detached, as a share of the detached volume;
        and the particles' own balance detached + emitted = deposited + suspended + lost.
dt:     total detached volume of the same rain with time_step dt, dt/2 and dt/4.
rest:   how many contacts a rain particle makes, and how many of its contact steps move < 1 mm.
rills:  rain (4 000 x 6) on the default island: the share of the erosion that falls in the 10 % of
        land cells with the highest D8 flow accumulation (uniform: 10 %), and the correlation of
        erosion with log accumulation, on the initial land.
river:  the river preset: how far along its slope the eroded channel reaches, and how wide it is.
tunnel: the tunnel preset: along how much of the crack matter was dug out (net), and the volume
        removed against the volume laid near the crack.
Each figure is printed as a line "name: value" so that before/after runs can be compared.
"""

import sys

import numpy as np

import atoll


def matter(result: atoll.ErosionResult) -> float:
    """The terrain's matter [m^3], measured from the returned arrays."""
    if result.mesh_based:
        return atoll.erosion_mesh.enclosed_volume(result.mesh_vertices, result.mesh_faces)
    if result.height is not None:
        cx, cy = result.cell_size
        return float(result.height.astype(np.float64).sum() * cx * cy)
    return float(result.density.astype(np.float64).sum() * result.voxel_size**3)


def run(preset: str, **overrides) -> atoll.ErosionResult:
    section = {"preset": preset}
    section.update(overrides)
    return atoll.erode({"version": 2, "erosion": section})


CASES = [
    ("height field (rain)", "rain", {}),
    ("layered (rain)", "rain", {"terrain": {"representation": "layered"}}),
    ("density voxels (coastal)", "coastal", {}),
    ("binary voxels (karst)", "karst", {}),
    ("implicit (meanders)", "meanders", {}),
    ("density voxels (tunnel)", "tunnel", {}),
    ("density voxels (wind)", "wind", {}),
    ("density voxels (volcano)", "volcano", {}),
    ("height field (river)", "river", {}),
]


def audit_matter() -> None:
    for label, preset, overrides in CASES:
        control = run(preset, particles=0, **overrides)
        eroded = run(preset, **overrides)
        r = eroded.report
        measured = matter(eroded) - matter(control)
        booked = r["deposited"] - r["detached"]
        detached = max(r["detached"], 1e-30)
        emitted = r.get("emitted", 0.0)
        particles = r["detached"] + emitted - r["deposited"] - r["suspended"] - r["lost"]
        print(
            f"{label}: detached {r['detached']:.4g} m3, measured change {measured:.4g}, booked {booked:.4g}, "
            f"created {100 * (measured - booked) / detached:+.3f} % of detached, "
            f"particles' balance {100 * particles / detached:+.3f} %, not_applied {r.get('not_applied', 0):.4g}"
        )


def audit_dt() -> None:
    base = atoll.resolve_erosion({"erosion": {"preset": "rain"}})["erosion"].get("time_step", 0.05)
    for k in (1, 2, 4):
        dt = base / k
        r = run("rain", time_step=dt, max_steps=2000 * k).report
        print(f"rain time_step {dt:g} s: detached {r['detached']:.4g} m3, contacts {r['contacts']}")


def audit_rest() -> None:
    result = run("rain", particles=50, iterations=1, record_trajectories=50)
    r = result.report
    steps = [np.linalg.norm(np.diff(t.astype(np.float64), axis=0), axis=1) for t in result.trajectories]
    moves = np.concatenate(steps)
    print(f"rain contacts per particle: {r['contacts'] / max(1, r['particles']):.1f}")
    print(f"rain path steps under 1 mm: {100 * np.mean(moves < 1e-3):.1f} %")


def d8_accumulation(height: np.ndarray) -> np.ndarray:
    """Cells draining through each cell (itself included), steepest-descent (D8) routing."""
    ny, nx = height.shape
    acc = np.ones(height.shape)
    order = np.argsort(height, axis=None)[::-1]
    offsets = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
    for flat in order:
        j, i = divmod(int(flat), nx)
        best, target = 0.0, None
        for dj, di in offsets:
            jj, ii = j + dj, i + di
            if 0 <= jj < ny and 0 <= ii < nx:
                drop = (height[j, i] - height[jj, ii]) / np.hypot(dj, di)
                if drop > best:
                    best, target = drop, (jj, ii)
        if target is not None:
            acc[target] += acc[j, i]
    return acc


def audit_rills() -> None:
    island = atoll.generate_island(atoll.default_scene())
    scene = {"erosion": {"preset": "rain", "particles": 4000, "iterations": 6, "water_level": 0.0}}
    r = atoll.erode(scene, height=island.height, origin=island.origin, cell_size=island.cell_size)
    initial = island.height.astype(np.float64)
    eroded = np.clip(initial - r.height.astype(np.float64), 0.0, None)
    land = initial > 0.0
    acc = d8_accumulation(initial)[land]
    e = eroded[land]
    top = acc >= np.quantile(acc, 0.9)
    print(f"rills: erosion in the top 10 % of accumulation: {100 * e[top].sum() / max(e.sum(), 1e-30):.1f} %")
    print(f"rills: correlation of erosion with log accumulation: {np.corrcoef(e, np.log(acc))[0, 1]:.3f}")


def audit_river() -> None:
    control = run("river", particles=0)
    r = run("river")
    cut = (control.height - r.height).astype(np.float64)  # (ny, nx), > 0 eroded
    cell = r.cell_size[0]
    reach = np.where(cut.max(axis=0) > max(0.5, 0.1 * cut.max()))[0]
    length = (reach.max() - reach.min() + 1) * cell if len(reach) else 0.0
    widths = [(cut[:, i] > 0.5 * cut[:, i].max()).sum() * cell for i in reach]
    print(f"river: deepest cut {cut.max():.1f} m, highest fill {-cut.min():.1f} m")
    width = np.median(widths) if widths else 0.0
    print(f"river: channel length {length:.0f} m of a {cut.shape[1] * cell:.0f} m slope, median width {width:.1f} m")


def tunnel_profile(result: atoll.ErosionResult) -> tuple[np.ndarray, float, float]:
    """Net voxels dug out per 1 m slab along the crack of the "tunnel" block (within 6 voxels of
    it), and the volumes removed and laid there [m^3]."""
    net = (result.voxel_erosion - result.voxel_deposition).astype(np.float64)  # (nz, ny, nx), > 0 dug
    nz, ny, nx = net.shape
    vs = result.voxel_size
    z = result.voxel_origin[2] + vs * (np.arange(nz) + 0.5)
    y = result.voxel_origin[1] + vs * (np.arange(ny) + 0.5)
    x = result.voxel_origin[0] + vs * (np.arange(nx) + 0.5)
    height, width, length = nz * vs, ny * vs, nx * vs
    crack_z = 0.7 * height - 0.6 * height * x / length  # native/src/erosion/InitialTerrains.cpp
    near = (np.abs(z[:, None, None] - crack_z[None, None, :]) < 6 * vs) & (np.abs(y - 0.5 * width) < 6 * vs)[None, :, None]
    dug = np.where(near, net, 0.0).sum(axis=(0, 1))
    removed = float(np.where(near, np.clip(net, 0, None), 0.0).sum() * vs**3)
    laid = float(np.where(near, np.clip(-net, 0, None), 0.0).sum() * vs**3)
    return dug, removed, laid


def audit_tunnel() -> None:
    dug, removed, laid = tunnel_profile(run("tunnel"))
    print(f"tunnel: slabs along the crack with more than a voxel dug out: {100 * np.mean(dug > 1.0):.0f} %")
    print(f"tunnel: removed {removed:.0f} m3, laid {laid:.0f} m3 near the crack")


if __name__ == "__main__":
    parts = sys.argv[1:] or ["matter", "dt", "rest", "rills", "river", "tunnel"]
    for part in parts:
        {
            "matter": audit_matter,
            "dt": audit_dt,
            "rest": audit_rest,
            "rills": audit_rills,
            "river": audit_river,
            "tunnel": audit_tunnel,
        }[part]()
