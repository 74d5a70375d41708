"""
Atoll native engine (use the `atoll` package)
"""
from __future__ import annotations
import numpy
import typing
__all__: list[str] = ['Cancelled', 'EcosystemResult', 'ErosionResult', 'InputError', 'IoError', 'Island', 'Job', 'LIMITS', 'REGIONS', 'REGION_COLOURS', 'RESISTANCE_BANDS', 'RING_REGIONS', 'SCENE_SECTIONS', 'SCENE_VERSION', 'check_scene', 'default_ecosystem_definitions', 'default_scene_json', 'erode', 'erosion_preset_json', 'erosion_preset_names', 'flow_accumulation', 'generate_island', 'island_grid', 'normalize_scene_json', 'resolve_erosion_scene', 'run_ecosystem', 'sample_mesh_heights', 'sky_exposure', 'vdb_summary', 'write_density_vdb', 'write_ecosystem_files', 'write_erosion_files', 'write_height_exr', 'write_height_vdb', 'write_island_files', 'write_mesh_ply', 'write_terrain_maps']
class Cancelled(RuntimeError):
    pass
class EcosystemResult:
    """
    What a scene's ecosystem section produced: the environment after its last iteration, the environmental objects alive then, one report per iteration
    """
    def objects_json(self) -> str:
        """
        The objects and the iterations as the CLI's <stem>.objects.json writes them
        """
    def preview(self) -> typing.Annotated[numpy.ndarray, numpy.uint8]:
        """
        (ny, nx, 3) uint8: the top view the CLI writes as <stem>.ecosystem.png (row 0 = north)
        """
    @property
    def base_height(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        (ny, nx) float32: the terrain the objects grew on, with the events' subsidence and uplift [m]
        """
    @property
    def cell_size(self) -> tuple[float, float]:
        """
        Spacing of the samples [m]
        """
    @property
    def currents(self) -> typing.Annotated[numpy.ndarray, numpy.float64]:
        """
        (ny, nx, 2) float64: the currents W = W_user + W_simulation + W_objects [m/s]
        """
    @property
    def erosion_passes(self) -> list:
        """
        The erosion passes between the rounds of a coupled scene: [{after_iteration, detached [m^3], deposited [m^3], hardness, erosion, deposition (ny, nx) float32 (hardness empty when not coupled) [m]}]
        """
    @property
    def height(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        (ny, nx) float32: the terrain H with the objects' height modifiers [m]
        """
    @property
    def materials(self) -> dict:
        """
        {material: (ny, nx) float64}: each environmental material [amount/m^2]
        """
    @property
    def objects(self) -> list:
        """
        The objects alive: [{id, type, skeleton ('point'|'curve'|'region'), points (n, 2) [m], age [s], fitness, iterations, forced}]
        """
    @property
    def origin(self) -> tuple[float, float]:
        """
        World position of sample [0, 0] [m]
        """
    @property
    def reports(self) -> list:
        """
        One per iteration: {spawned, died, alive, material_steps}
        """
    @property
    def section_json(self) -> str:
        """
        The section as it ran, JSON text
        """
    @property
    def temperature(self) -> float:
        """
        Surface temperature [°C]
        """
    @property
    def time(self) -> float:
        """
        Simulated time [s]
        """
    @property
    def type_colors(self) -> dict:
        """
        {type: (r, g, b)}: each object type's display colour, linear RGB in [0, 1]
        """
    @property
    def water_level(self) -> float:
        """
        L [m]
        """
class ErosionResult:
    """
    What an erosion run produced. Height-based representations fill height/erosion/deposition ((ny, nx) float32 [m]); volumetric ones density/voxel_erosion/voxel_deposition ((nz, ny, nx) float32, fractions of a voxel); the "mesh" representation vertex_erosion/vertex_deposition (per vertex [m]). Every run has a triangle mesh of its surface. The arrays are views of the result (no copies).
    """
    def __getstate__(self) -> tuple:
        ...
    def __init__(self, **kwargs) -> None:
        """
        An ErosionResult from its fields as keyword arguments (arrays read back from files)
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def cell_size(self) -> tuple[float, float] | None:
        """
        Spacing of the height samples [m]
        """
    @property
    def density(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Final density (nz, ny, nx) [0, 1]
        """
    @property
    def deposition(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Height added (ny, nx) [m]
        """
    @property
    def erosion(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Height removed (ny, nx) [m]
        """
    @property
    def height(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Final heights (ny, nx) [m]
        """
    @property
    def height_based(self) -> bool:
        """
        True when the result is a height field
        """
    @property
    def mesh_based(self) -> bool:
        """
        True for the "mesh" representation
        """
    @property
    def mesh_faces(self) -> typing.Annotated[numpy.ndarray, numpy.int32]:
        """
        Triangles of the surface mesh (m, 3) int32, counter-clockwise seen from outside
        """
    @property
    def mesh_vertices(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        Vertices of the surface mesh (n, 3) float32 [m]
        """
    @property
    def origin(self) -> tuple[float, float] | None:
        """
        World position of height sample (0, 0) [m]
        """
    @property
    def preset(self) -> str:
        """
        The preset's name
        """
    @property
    def report(self) -> dict:
        """
        The mass balance: detached, deposited, emitted, suspended, lost, not_applied, volume_before/after [m^3], particles, steps, contacts, skipped_emissions, conserves_matter, balanced, flow_refreshes
        """
    @property
    def representation(self) -> str:
        """
        height_field, layered, density_voxels, binary_voxels, implicit or mesh
        """
    @property
    def scene(self) -> typing.Any:
        """
        The resolved erosion section (the preset with the scene's overrides), as a dict
        """
    @property
    def trajectories(self) -> list[typing.Annotated[numpy.ndarray, numpy.float32]]:
        """
        Recorded particle paths, (k, 3) float32 each [m] (record_trajectories)
        """
    @property
    def vertex_deposition(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        "mesh" representation: how far each vertex moved out [m]
        """
    @property
    def vertex_erosion(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        "mesh" representation: how far each vertex moved in [m]
        """
    @property
    def voxel_deposition(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Density added (nz, ny, nx)
        """
    @property
    def voxel_erosion(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Density removed (nz, ny, nx)
        """
    @property
    def voxel_material(self) -> typing.Annotated[numpy.ndarray, numpy.float32] | None:
        """
        Hardness per voxel (1 = reference rock), when the terrain has one
        """
    @property
    def voxel_origin(self) -> tuple[float, float, float] | None:
        """
        World position of voxel (0, 0, 0)'s centre [m]
        """
    @property
    def voxel_size(self) -> float | None:
        """
        Edge of a voxel [m]
        """
class InputError(ValueError):
    pass
class IoError(OSError):
    pass
class Island:
    """
    A generated island. Arrays are (ny, nx): row j is the world-Y index, column i the world-X index; they are views of the island (no copies).
    """
    def __getstate__(self) -> tuple:
        ...
    def __init__(self, height: typing.Annotated[numpy.ndarray, numpy.float32], regions: typing.Annotated[numpy.ndarray, numpy.uint8], coral: typing.Annotated[numpy.ndarray, numpy.float32], xtilde: typing.Annotated[numpy.ndarray, numpy.float32], origin: tuple[float, float], cell_size: tuple[float, float], water_level: float, center: tuple[float, float]) -> None:
        """
        An island from its fields (arrays read back from a file)
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def positions(self) -> tuple[typing.Annotated[numpy.ndarray, numpy.float64], typing.Annotated[numpy.ndarray, numpy.float64]]:
        """
        World (x, y) of every sample as two (ny, nx) arrays [m]
        """
    @property
    def cell_size(self) -> tuple[float, float]:
        """
        Sample spacing (dx, dy) [m]
        """
    @property
    def center(self) -> tuple[float, float]:
        """
        Island centre (x, y) [m]
        """
    @property
    def coral(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        float32, coral thickness above the subsided terrain [m]
        """
    @property
    def height(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        float32, terrain height [m]
        """
    @property
    def origin(self) -> tuple[float, float]:
        """
        World (x, y) of sample [0, 0] [m]
        """
    @property
    def regions(self) -> typing.Annotated[numpy.ndarray, numpy.uint8]:
        """
        uint8, region id (atoll.REGIONS)
        """
    @property
    def shape(self) -> tuple[int, int]:
        """
        (ny, nx)
        """
    @property
    def water_level(self) -> float:
        """
        L [m]
        """
    @property
    def xtilde(self) -> typing.Annotated[numpy.ndarray, numpy.float32]:
        """
        float32, piecewise parametric distance x~ (eq. 2.1)
        """
class Job:
    """
    Progress and cancellation of a long job
    """
    def __init__(self) -> None:
        ...
    def cancel(self) -> None:
        ...
    @property
    def cancelled(self) -> bool:
        ...
    @property
    def progress(self) -> float:
        ...
def check_scene(scene_json: str) -> list[str]:
    """
    Checks every section of a scene without running it (as `atoll validate`); returns one line per section
    """
def default_ecosystem_definitions() -> str:
    """
    The built-in ecosystem definitions (materials and object types of thesis ch. 3) as JSON text
    """
def default_scene_json() -> str:
    """
    The built-in default scene as JSON text
    """
def erode(scene_json: str, height: typing.Annotated[numpy.ndarray, numpy.float32] | None = None, origin: tuple[float, float] = (0.0, 0.0), cell_size: tuple[float, float] = (1.0, 1.0), job: Job = None, threads: int = 0, mesh_vertices: typing.Annotated[numpy.ndarray, numpy.float32] | None = None, mesh_faces: typing.Annotated[numpy.ndarray, numpy.int64] | None = None) -> ErosionResult:
    """
    Runs a scene's erosion section; returns an ErosionResult (numpy views of its grids and mesh, the mass balance)
    """
def erosion_preset_json(name: str) -> str:
    """
    A built-in erosion preset as JSON text
    """
def erosion_preset_names() -> list[str]:
    """
    Names of the built-in erosion presets
    """
def flow_accumulation(height: typing.Annotated[numpy.ndarray, numpy.float32], cell_size: tuple[float, float] = (1.0, 1.0)) -> typing.Annotated[numpy.ndarray, numpy.float32]:
    """
    D8 flow accumulation of a (ny, nx) height grid [m]: the samples draining through each sample, itself included
    """
def generate_island(scene_json: str, job: Job = None) -> Island:
    """
    Generates the island of a scene; returns an Island
    """
def island_grid(scene_json: str) -> tuple:
    """
    Validates the island of a scene; returns (nx, ny, origin, cell_size)
    """
def normalize_scene_json(scene_json: str) -> str:
    """
    Parses and migrates a scene document; returns it with every field of its island section written and its other sections as given
    """
def resolve_erosion_scene(scene_json: str) -> str:
    """
    The preset with the scene's overrides applied, validated, as JSON text
    """
def run_ecosystem(scene_json: str, height: typing.Annotated[numpy.ndarray, numpy.float32] | None = None, origin: tuple[float, float] = (0.0, 0.0), cell_size: tuple[float, float] = (1.0, 1.0), job: Job = None, threads: int = 0, mask: typing.Annotated[numpy.ndarray, numpy.float64] | None = None) -> EcosystemResult:
    """
    Runs a scene's ecosystem section; returns an EcosystemResult
    """
def sample_mesh_heights(vertices: typing.Annotated[numpy.ndarray, numpy.float32], triangles: typing.Annotated[numpy.ndarray, numpy.uint32], origin: tuple[float, float], cell_size: tuple[float, float], shape: tuple[int, int], missing: float) -> typing.Annotated[numpy.ndarray, numpy.float32]:
    """
    Height of the highest surface of a triangle mesh over each grid sample (Embree ray queries)
    """
def sky_exposure(height: typing.Annotated[numpy.ndarray, numpy.float32], origin: tuple[float, float], cell_size: tuple[float, float], rays: int = 32, seed: int = 0) -> typing.Annotated[numpy.ndarray, numpy.float32]:
    """
    Cosine-weighted fraction of the sky visible from each sample (Embree ray queries)
    """
def vdb_summary(path: str) -> list:
    """
    Names, active voxel counts and world bounds of the grids of a VDB file
    """
def write_density_vdb(density: typing.Annotated[numpy.ndarray, numpy.float32], erosion: typing.Annotated[numpy.ndarray, numpy.float32] | None, deposition: typing.Annotated[numpy.ndarray, numpy.float32] | None, origin: tuple[float, float, float], voxel_size: float, path: str, material: typing.Annotated[numpy.ndarray, numpy.float32] | None = None) -> None:
    """
    Writes density (and erosion/deposition/material) voxels as sparse VDB float grids
    """
def write_ecosystem_files(result: EcosystemResult, folder: str, stem: str = 'scene') -> list[str]:
    """
    Writes an EcosystemResult as the CLI does (all files or none); returns the paths
    """
def write_erosion_files(result: ErosionResult, folder: str, stem: str) -> list[str]:
    """
    Writes <stem>.exr (height-based) or <stem>.vdb (volumetric), <stem>.ply and <stem>.erosion.json, all or none; returns their paths (the CLI's writer)
    """
def write_height_exr(path: str, channels: list[tuple[str, typing.Annotated[numpy.ndarray, numpy.float32]]], origin: tuple[float, float], cell_size: tuple[float, float]) -> None:
    """
    Writes named (ny, nx) float grids as the FLOAT channels of an EXR (north up)
    """
def write_height_vdb(height: typing.Annotated[numpy.ndarray, numpy.float32], origin: tuple[float, float], cell_size: tuple[float, float], path: str, voxel_size: float, bottom: float) -> None:
    """
    Writes the ground under a height field as a VDB 'density' grid
    """
def write_island_files(island: Island, folder: str, stem: str) -> dict:
    """
    Writes <folder>/<stem>.exr/.png/.ply (the CLI's writer); returns their paths
    """
def write_mesh_ply(path: str, vertices: typing.Annotated[numpy.ndarray, numpy.float32], faces: typing.Annotated[numpy.ndarray, numpy.int32], attributes: dict[str, typing.Annotated[numpy.ndarray, numpy.float32]] = {}) -> None:
    """
    Writes a triangle mesh as binary PLY, with optional per-vertex float attributes {name: (n,) array}
    """
def write_terrain_maps(folder: str, stem: str, height: typing.Annotated[numpy.ndarray, numpy.float32], origin: tuple[float, float], cell_size: tuple[float, float], regions: typing.Annotated[numpy.ndarray, numpy.uint8] | None = None, erosion: typing.Annotated[numpy.ndarray, numpy.float32] | None = None, deposition: typing.Annotated[numpy.ndarray, numpy.float32] | None = None) -> dict:
    """
    Writes <folder>/<stem>.height.exr/.height.png, mask_<region>.png, erosion/sediment/change.png, flow.png, .layers.exr and .maps.json from (ny, nx) grids [m], all or none (docs/maps.md); returns their paths by map name
    """
LIMITS: dict = {'world_extent': 10000000.0, 'max_length': 20000000.0, 'grid_side': 8192, 'grid_samples': 67108864, 'stroke_points': 100000, 'curve_samples': 1000000, 'json_depth': 64, 'document_bytes': 67108864, 'particles_per_iteration': 1000000, 'iterations': 10000, 'particles': 10000000, 'particle_steps': 100000, 'voxels': 134217728, 'fluid_cells_per_side': 256, 'fluid_cells': 4194304, 'fluid_steps': 10000, 'mesh_triangles': 4194304}
REGIONS: tuple = ('island', 'beach', 'lagoon', 'back_reef', 'reef_crest', 'fore_reef', 'abyss')
REGION_COLOURS: tuple = ((0.20000000298023224, 0.3199999928474426, 0.10000000149011612), (0.8500000238418579, 0.7599999904632568, 0.5199999809265137), (0.3499999940395355, 0.800000011920929, 0.7799999713897705), (0.6200000047683716, 0.699999988079071, 0.44999998807907104), (0.8500000238418579, 0.550000011920929, 0.44999998807907104), (0.25, 0.44999998807907104, 0.550000011920929), (0.03999999910593033, 0.10000000149011612, 0.25))
RESISTANCE_BANDS: tuple = ('island', 'beach', 'lagoon', 'reef', 'fore_reef', 'abyss')
RING_REGIONS: tuple = ('island', 'beach', 'lagoon', 'reef', 'abyss')
SCENE_SECTIONS: tuple = ('island', 'erosion', 'ecosystem')
SCENE_VERSION: int = 2
