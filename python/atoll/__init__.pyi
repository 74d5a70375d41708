"""Typed view of the `atoll` package for editors and type checkers: the package loads its names
lazily (PEP 562, see __init__.py), so they are re-exported here from the modules that define them."""

from . import ecosystem as ecosystem
from . import erosion as erosion
from . import erosion_mesh as erosion_mesh
from . import erosion_scale as erosion_scale
from . import erosion_spec as erosion_spec
from . import files as files
from . import island as island
from . import island_presets as island_presets
from . import island_surface as island_surface
from . import jobs as jobs
from . import maps as maps
from . import mesh_grid as mesh_grid
from . import profile_landmarks as profile_landmarks
from . import regions as regions
from . import scene as scene
from . import sketch as sketch
from . import terrain as terrain
from . import worker as worker
from ._atoll import LIMITS as LIMITS
from ._atoll import Cancelled as Cancelled
from ._atoll import Job as Job
from .ecosystem import EcosystemResult as EcosystemResult
from .ecosystem import default_definitions as default_definitions
from .ecosystem import run_ecosystem as run_ecosystem
from .ecosystem import write_ecosystem_outputs as write_ecosystem_outputs
from .erosion import EROSION_PRESETS as EROSION_PRESETS
from .erosion import ErosionResult as ErosionResult
from .erosion import erode as erode
from .erosion import erosion_preset as erosion_preset
from .erosion import resolve_erosion as resolve_erosion
from .erosion import write_erosion_outputs as write_erosion_outputs
from .island import Island as Island
from .island import generate_island as generate_island
from .island import heightfield_mesh as heightfield_mesh
from .island import write_outputs as write_outputs
from .maps import write_erosion_maps as write_erosion_maps
from .maps import write_island_maps as write_island_maps
from .maps import write_maps as write_maps
from .regions import REGION_COLOURS as REGION_COLOURS
from .regions import REGION_IDS as REGION_IDS
from .regions import REGIONS as REGIONS
from .regions import RESISTANCE_BANDS as RESISTANCE_BANDS
from .regions import RING_REGIONS as RING_REGIONS
from .scene import SCENE_SECTIONS as SCENE_SECTIONS
from .scene import SCENE_VERSION as SCENE_VERSION
from .scene import SceneError as SceneError
from .scene import default_scene as default_scene
from .scene import load_scene as load_scene
from .scene import normalize_scene as normalize_scene
from .scene import save_scene as save_scene
from .scene import validate_scene as validate_scene
from .terrain import sample_mesh_heights as sample_mesh_heights
from .terrain import sky_exposure as sky_exposure
from .terrain import vdb_summary as vdb_summary
from .terrain import write_height_vdb as write_height_vdb

__version__: str
__all__: list[str]

def native_loaded() -> bool: ...
