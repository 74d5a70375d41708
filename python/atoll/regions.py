"""Region labels of an island, as the engine defines them (native/include/atoll/island/Region.h)."""

from . import _atoll

#: Region names in id order (id = index): island, beach, lagoon, back_reef, reef_crest, fore_reef, abyss.
REGIONS = tuple(_atoll.REGIONS)
#: Region name -> id.
REGION_IDS = {name: i for i, name in enumerate(REGIONS)}
#: Names of the top-view rings, centre outwards; each is the outer boundary of one band.
RING_REGIONS = tuple(_atoll.RING_REGIONS)
#: Bands that take a wind resistance value, centre outwards.
RESISTANCE_BANDS = tuple(_atoll.RESISTANCE_BANDS)
#: Region name -> linear RGB colour (0..1) used by previews and the default material.
REGION_COLOURS = {name: tuple(c) for name, c in zip(REGIONS, _atoll.REGION_COLOURS, strict=False)}
