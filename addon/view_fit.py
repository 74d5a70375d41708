"""The 3D viewports and the scene camera fitted to a terrain kilometres wide.

Blender's defaults are for objects of metres: a viewport clips at 1 000 m (from 0.01 m) and a new
camera at 100 m, so a 5 km island sketch is cut off in the viewport and the render. Fitting
raises the far clip to ten times the terrain's extent, raises the near clip with it so that their
ratio stays at 10^5 (the depth buffer's precision), never lowers either, and centres the
viewports on the terrain at a distance that shows it whole (their angle stays the artist's).
"""

import bpy

#: Far clip distance as a multiple of the terrain's extent [1].
FAR_EXTENTS = 10.0
#: Largest ratio of the far clip to the near clip [1].
DEPTH_RATIO = 1.0e5
#: Viewing distance as a multiple of the terrain's extent [1].
VIEW_EXTENTS = 1.5


def _clips(start, end, extent):
    end = max(end, FAR_EXTENTS * extent)
    return max(start, end / DEPTH_RATIO), end


def fit_views(context, centre, extent):
    """Fits every 3D viewport of every screen and the scene camera to a terrain *extent* metres
    wide around *centre* (x, y, z) [m]."""
    extent = max(float(extent), 1.0)
    for screen in bpy.data.screens:
        for area in screen.areas:
            if area.type != "VIEW_3D":
                continue
            for space in area.spaces:
                if space.type != "VIEW_3D":
                    continue
                space.clip_start, space.clip_end = _clips(space.clip_start, space.clip_end, extent)
                view = space.region_3d
                if view is not None:
                    view.view_location = centre
                    view.view_distance = VIEW_EXTENTS * extent
    camera = context.scene.camera
    if camera is not None and camera.type == "CAMERA":
        camera.data.clip_start, camera.data.clip_end = _clips(camera.data.clip_start, camera.data.clip_end, extent)
