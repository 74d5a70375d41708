"""Operators: a few lines each over the `atoll` API: read the sketch or the mesh -> spec ->
run the engine (atoll.jobs: in Blender's process or a worker process, as the preferences say)
-> write the result.

Island from Sketch and Erode do all the fallible work first (read, build the spec, run the
engine, check its arrays) and only then write into bpy.data, so that an error leaves the
file exactly as it was.
"""

import contextlib
import json
import os
import time
import traceback
from dataclasses import dataclass

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, StringProperty
from mathutils import Vector

from .. import (
    ecosystem_build,
    ecosystem_inputs,
    engine,
    erosion_build,
    erosion_stack,
    exaggeration,
    profile_ticks,
    scene_build,
    sketch,
    view_fit,
)
from .layout import ATOLL_UL_ecosystem_events, draw_ecosystem_parameters, draw_erosion_parameters, draw_parameters
from .pref import export_directory, use_worker_process
from .props import (
    ECOSYSTEM_PARAMETER_NAMES,
    EROSION_PARAMETER_NAMES,
    PARAMETER_NAMES,
    PRESET_PARAMETER_NAMES,
    ecosystem_parameters,
    ecosystem_values,
    erosion_parameters,
    erosion_preset_values,
    erosion_values,
    event_values,
    island_parameters,
    parameter_values,
)


class AtollInputError(ValueError):
    """A problem with the artist's input (sketch, parameters or engine validation)."""


@dataclass
class IslandPlan:
    """What Island from Sketch will write, computed without touching bpy.data."""

    scene: dict
    prepared: object  # atoll.island_surface.IslandSurface
    engine_ms: float
    sketch_name: str = ""  # the sketch it was read from (which remembers the objects it made)


def load_engine():
    """The engine, loaded; AtollInputError saying why if it cannot be."""
    try:
        return engine.load()
    except engine.EngineMissingError as err:
        raise AtollInputError(str(err)) from err


def read_island_scene(context, values, sketch_object=None):
    """``(sketch object, scene dict)``: the sketch read with the flat island parameters *values*.
    Raises AtollInputError. Nothing in bpy.data changes."""
    atoll = load_engine()
    obj = sketch_object if sketch_object is not None else sketch.find_sketch(context)
    if obj is None:
        raise AtollInputError(
            "No Atoll sketch: select the Atoll Sketch grease-pencil object or create one with New Island Sketch"
        )
    try:
        return obj, sketch.scene_from_sketch(obj, values, atoll.default_scene(), context.scene.frame_current)
    except ValueError as err:  # atoll.sketch.SketchError
        raise AtollInputError(f"Sketch '{obj.name}': {err}") from err


def island_job(scene, use_worker=False):
    """The engine job that generates *scene*'s island (``atoll.jobs.IslandJob``), not started."""
    return load_engine().jobs.IslandJob(scene, worker=use_worker)


def finish_island_plan(sketch_name, scene, job, values, use_worker=False, seconds=0.0):
    """The plan of a finished island job: its island laid out as a mesh. Raises AtollInputError
    (and atoll.Cancelled for a cancelled job). Nothing in bpy.data changes."""
    atoll = engine.get()
    try:
        start = time.perf_counter()
        island = job.result().result
        prepared = atoll.island_surface.island_surface(island, scene)
        engine_ms = 1000.0 * (seconds + time.perf_counter() - start)
    except atoll.Cancelled:
        raise
    except MemoryError as err:
        raise AtollInputError(f"Not enough memory for a {values.get('resolution')}² island; lower the resolution") from err
    except ValueError as err:  # atoll.SceneError is a ValueError
        raise AtollInputError(f"Sketch '{sketch_name}': {atoll.sketch.explain_scene_error(err)}") from err
    except RuntimeError as err:
        if not use_worker:
            raise
        raise AtollInputError(f"The Atoll engine process failed: {err}") from err
    return IslandPlan(scene=scene, prepared=prepared, engine_ms=engine_ms, sketch_name=sketch_name)


def plan_island(context, values, sketch_object=None, use_worker=False):
    """Read the sketch, run the engine and lay the island out. Raises AtollInputError.

    *values* are the flat island parameters (see ui.props). With *use_worker* the engine
    runs in a child process (``atoll.worker``). Nothing in bpy.data changes.
    """
    obj, scene = read_island_scene(context, values, sketch_object)
    return plan_scene_island(obj.name, scene, values, use_worker)


def plan_scene_island(sketch_name, scene, values, use_worker=False):
    """Run the engine on a scene dict in the foreground and lay its island out (the plan of
    *sketch_name*'s island). Raises AtollInputError. Nothing in bpy.data changes."""
    job = island_job(scene, use_worker)
    start = time.perf_counter()
    try:
        job.run()
    except Exception:  # kept by the job: finish_island_plan reports it
        if not job.done:
            raise
    return finish_island_plan(sketch_name, scene, job, values, use_worker, time.perf_counter() - start)


#: Custom properties of a sketch pointing at the island and water objects it made last.
ISLAND_POINTER, WATER_POINTER = "atoll_island", "atoll_water"


def confirm(context, operator, event, title, message, confirm_text):
    """Asks before *operator* runs (a dialog; background Blender confirms at once)."""
    return context.window_manager.invoke_confirm(
        operator, event, title=title, message=message, confirm_text=confirm_text, icon="WARNING"
    )


def _sketch_island(context, sketch_object=None):
    """The island object the sketch's next run updates (its own, even renamed), or None."""
    obj = sketch_object if sketch_object is not None else sketch.find_sketch(context)
    known = obj.get(ISLAND_POINTER) if obj is not None else None
    return scene_build.target_object(scene_build.ISLAND_NAME, known)


def eroded_island(context, sketch_object=None):
    """That island when an Erode replaced its terrain (the run is recorded on it), else None."""
    island = _sketch_island(context, sketch_object)
    return island if island is not None and erosion_build.EROSION_PROPERTY in island else None


def erosion_summary(island):
    """ "preset rain, 200 × 2" for the erosion recorded on an island."""
    try:
        section = json.loads(island[erosion_build.EROSION_PROPERTY]).get("erosion", {})
    except (TypeError, ValueError, AttributeError):
        return "an erosion"
    return f"preset {section.get('preset', '?')}, {section.get('particles', '?')} × {section.get('iterations', '?')}"


def apply_plan(context, plan, island_object=None):
    """Write a plan into the file: island and water objects (the sketch's own, from the last run,
    even renamed; *island_object* when given). Returns the island object."""
    atoll = engine.get()
    drawn_by = bpy.data.objects.get(plan.sketch_name) if plan.sketch_name else None
    known = (drawn_by.get(ISLAND_POINTER), drawn_by.get(WATER_POINTER)) if drawn_by is not None else (None, None)
    if island_object is not None:
        known = (island_object, known[1])
    island, water = scene_build.build(
        context.scene,
        plan.prepared,
        atoll.REGIONS,
        atoll.REGION_COLOURS,
        plan.scene,
        island_object=known[0],
        water_object=known[1],
    )
    if drawn_by is not None:
        drawn_by[ISLAND_POINTER], drawn_by[WATER_POINTER] = island, water
        profile_ticks.refresh_if_shown(drawn_by, context.scene.frame_current)
    exaggeration.show(context.scene)
    # The terrain is the sketch's again: no erosion is recorded on it any more.
    for key in (erosion_build.EROSION_PROPERTY, erosion_build.REPORT_PROPERTY, erosion_build.WARNINGS_PROPERTY):
        if key in island:
            del island[key]
    return island


def _engine_poll(cls):
    if not engine.available():
        cls.poll_message_set("The Atoll engine is missing; reinstall the extension")
        return False
    return True


class ATOLL_OT_new_island_sketch(bpy.types.Operator):
    """Create a grease-pencil sketch of the default island: top-view rings, a front-view profile and wind strokes"""

    bl_idname = "atoll.new_island_sketch"
    bl_label = "New Island Sketch"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode to add a sketch")
            return False
        return True

    def execute(self, context):
        try:
            atoll = engine.load()
            scene = atoll.default_scene()
            atoll.sketch.sketch_strokes(scene)  # fails before anything is created
        except Exception as err:
            self.report({"ERROR"}, f"Cannot create the sketch: {err}")
            return {"CANCELLED"}
        try:
            collection = scene_build.ensure_collection(context.scene)
            obj = sketch.create_sketch(scene, atoll.REGION_COLOURS, collection)
            for other in context.selected_objects:
                other.select_set(False)
            context.view_layer.objects.active = obj
            obj.select_set(True)
            # The sketch is kilometres wide: the viewports and the camera must see all of it.
            low, high = sketch.sketch_bounds(obj)
            view_fit.fit_views(
                context, tuple(0.5 * (a + b) for a, b in zip(low, high, strict=True)), max(high[0] - low[0], high[1] - low[1])
            )
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Cannot create the sketch: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Created '{obj.name}': draw over its layers, then use Island from Sketch")
        return {"FINISHED"}


ISLAND_STATUS_FORMAT = "Atoll: generating the island… {percent} % (Esc to cancel)"


class _BackgroundJob:
    """What the operators that run an engine job in the background share: a timer that polls
    ``self._job``, the status bar, and cancelling the job when Blender ends the operator."""

    def _begin_modal(self, context, status):
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        _set_status(context, status)
        return {"RUNNING_MODAL"}

    def _end_modal(self, context):
        timer = getattr(self, "_timer", None)
        if timer is not None:
            context.window_manager.event_timer_remove(timer)
            self._timer = None
        _set_status(context, None)

    def cancel(self, context):  # Blender ends the modal operator (window closed, file loaded)
        job = getattr(self, "_job", None)
        if job is not None:
            job.cancel()
        self._end_modal(context)


class ATOLL_OT_island_from_sketch(_BackgroundJob, bpy.types.Operator):
    """Generate the island terrain, its materials and the water surface from the Atoll sketch. \
Runs in the background with a progress in the status bar; Esc cancels"""

    bl_idname = "atoll.island_from_sketch"
    bl_label = "Island from Sketch"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        **island_parameters(for_operator=True),
        "reapply_erosions": BoolProperty(
            name="Re-apply Erosions",
            description="Apply the island's recorded erosions again, in order, on the rebuilt island "
            "(off: the rebuilt island is the sketch's, and its erosion stack is discarded)",
            default=True,
        ),
    }

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        if sketch.find_sketch(context) is None:
            cls.poll_message_set("Select the Atoll Sketch grease-pencil object (or create one with New Island Sketch)")
            return False
        return True

    def _sync_from_scene(self, context):
        """Take the sidebar values (``scene.atoll``) for every parameter not set on this call
        (properties are SKIP_SAVE, so a button press sets none; a redo has them all set)."""
        settings = getattr(context.scene, "atoll", None)
        if settings is None:
            return
        for name in PARAMETER_NAMES:
            if not self.properties.is_property_set(name):
                setattr(self, name, getattr(settings, name))

    def invoke(self, context, event):
        self._sync_from_scene(context)
        eroded = eroded_island(context)
        if eroded is not None and not (self.reapply_erosions and erosion_stack.steps_of(eroded)):
            return confirm(
                context,
                self,
                event,
                "Discard the erosion?",
                f"'{eroded.name}' was eroded ({erosion_summary(eroded)}). Rebuilding it from the sketch "
                "discards that erosion (Undo brings it back).",
                "Rebuild",
            )
        if not has_event_loop(context):  # no events would ever reach modal(): run it here
            return self.execute(context)
        return self._start_modal(context)

    # -- in the background, with a progress in the status bar and Esc to cancel --
    def _start_modal(self, context):
        self._started_at = time.perf_counter()
        try:
            values = parameter_values(self)
            obj, scene = read_island_scene(context, values)
            self._job = island_job(scene, use_worker_process(context)).start()
        except AtollInputError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        except Exception as err:  # the worker process cannot start
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        self._island_run = (obj.name, scene, values)
        self._writing = False
        return self._begin_modal(context, ISLAND_STATUS_FORMAT.format(percent=0))

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS" and not self._writing:
            self._job.cancel()  # returns at once; the run stops on its own and is dropped
            self._end_modal(context)
            self.report({"INFO"}, "Island from Sketch cancelled: the scene is unchanged")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        done, progress = self._job.poll()
        if not done:
            _set_status(context, ISLAND_STATUS_FORMAT.format(percent=int(100.0 * progress)))
            return {"RUNNING_MODAL"}
        if not self._writing:  # one more tick, so that the status bar shows the writing
            self._writing = True
            _set_status(context, "Atoll: writing the island mesh…")
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        name, scene, values = self._island_run
        atoll = engine.get()
        try:
            plan = finish_island_plan(name, scene, self._job, values, self._job.worker)
        except atoll.Cancelled:
            self.report({"INFO"}, "Island from Sketch cancelled: the scene is unchanged")
            return {"CANCELLED"}
        except AtollInputError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        return self._write(context, plan, self._started_at, None)

    def execute(self, context):
        try:
            self._sync_from_scene(context)
            start = time.perf_counter()
            eroded = eroded_island(context)
            kept = self.reapply_erosions and erosion_stack.steps_of(eroded)
            discarded = erosion_summary(eroded) if eroded is not None and not kept else None
            plan = plan_island(context, parameter_values(self), use_worker=use_worker_process(context))
        except AtollInputError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        return self._write(context, plan, start, discarded)

    def _write(self, context, plan, start, discarded):
        """Write a plan into the file, apply the island's erosion stack again, and report it."""
        drawn_by = bpy.data.objects.get(plan.sketch_name)
        before = _sketch_island(context, drawn_by) if drawn_by is not None else None
        steps = erosion_stack.steps_of(before) if self.reapply_erosions else []
        try:
            island = apply_plan(context, plan)
            if not steps:
                erosion_stack.set_steps(island, [])
            else:
                try:
                    erosion_stack.apply_steps(context, island, steps, export_directory(context))
                except erosion_stack.StackError as err:
                    self.report({"WARNING"}, str(err))
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll could not build the island: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        total_ms = 1000.0 * (time.perf_counter() - start)
        stats = f"{plan.prepared.nx}×{plan.prepared.ny}, {total_ms:.0f} ms " f"(engine {plan.engine_ms:.0f} ms)"
        settings = getattr(context.scene, "atoll", None)
        if settings is not None:
            settings.last_stats = stats
            # The sidebar takes the values this island was made with: a tweak in the redo panel
            # is what the next button press starts from.
            for name in PARAMETER_NAMES:
                if getattr(settings, name) != getattr(self, name):
                    setattr(settings, name, getattr(self, name))
        if steps:
            stats += f", {len(steps)} erosion{'s' if len(steps) > 1 else ''} re-applied"
            if settings is not None:
                settings.last_stats = stats
        if discarded is not None:
            self.report({"WARNING"}, f"Rebuilt from the sketch: the erosion ({discarded}) was discarded; Undo brings it back")
        else:
            self.report({"INFO"}, f"Atoll island {stats}")
        return {"FINISHED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_parameters(layout, self)
        layout.prop(self, "reapply_erosions")


class ATOLL_OT_export_island(bpy.types.Operator):
    """Write the active Atoll island as it is in the scene: EXR, PNG and PLY files, and its data maps for other terrain tools"""

    bl_idname = "atoll.export_island"
    bl_label = "Export Island Terrain"
    bl_options = {"REGISTER"}

    directory: StringProperty(name="Folder", description="Folder to write the terrain files into", subtype="DIR_PATH")
    stem: StringProperty(name="File Name", description="Name of the files, without extension", default="island")
    maps: BoolProperty(
        name="Data Maps",
        description="Also write the height as a float EXR and a 16-bit PNG, a mask per region, the erosion, sediment, "
        "net change and flow maps, and a multi-channel EXR named like Houdini's height-field layers (docs/maps.md)",
        default=True,
    )

    @staticmethod
    def _island(context):
        obj = context.active_object
        if obj is not None and scene_build.SCENE_PROPERTY in obj:
            return obj
        obj = context.scene.objects.get(scene_build.ISLAND_NAME)
        return obj if obj is not None and scene_build.SCENE_PROPERTY in obj else None

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        if cls._island(context) is None:
            cls.poll_message_set("Generate an island first (Island from Sketch)")
            return False
        return True

    def invoke(self, context, event):
        if not self.directory:
            self.directory = export_directory(context)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        obj = self._island(context)
        try:
            atoll = engine.load()
            scene = json.loads(obj[scene_build.SCENE_PROPERTY])
            directory = bpy.path.abspath(self.directory or export_directory(context))
            island = atoll.jobs.IslandJob(scene, worker=use_worker_process(context)).run().result
            # What is in the scene: the mesh's own heights (an Erode or sculpting changed them),
            # on the island's grid, with its regions, coral and x~.
            heights = scene_build.mesh_grid_heights(obj, island)
            if heights is not None and not np.array_equal(heights, island.height):
                island = atoll.Island(
                    heights,
                    np.array(island.regions),
                    np.array(island.coral),
                    np.array(island.xtilde),
                    island.origin,
                    island.cell_size,
                    island.water_level,
                    island.center,
                )
            paths = atoll.write_outputs(island, directory, stem=self.stem or "island")
            if self.maps:
                erosion, deposition = (
                    (scene_build.grid_attribute(obj, name, island.height.shape) for name in ("erosion", "deposition"))
                    if heights is not None
                    else (None, None)
                )
                maps = atoll.write_maps(
                    directory,
                    self.stem or "island",
                    island.height,
                    island.origin,
                    island.cell_size,
                    regions=island.regions,
                    erosion=erosion,
                    deposition=deposition,
                )
                paths = {**paths, **{f"map {name}": path for name, path in maps.items()}}
        except Exception as err:
            self.report({"ERROR"}, f"Export failed: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        self.report({"INFO"}, "Wrote " + ", ".join(os.path.basename(p) for p in paths.values()) + f" to {directory}")
        return {"FINISHED"}


# --------------------------------------------------------------------------------------
# Erosion
# --------------------------------------------------------------------------------------

STATUS_FORMAT = "Atoll: eroding… {percent} % (Esc to cancel)"


def has_event_loop(context):
    """Whether a modal operator gets events here (not in background Blender or the bpy module)."""
    return not bpy.app.background and context.window is not None


def _set_status(context, text):
    workspace = getattr(context, "workspace", None)
    if workspace is not None:
        with contextlib.suppress(Exception):  # no status bar (background): nothing to show
            workspace.status_text_set(text)


def _terrain_job_poll(cls, context, object_mode, select_mesh, busy):
    """Whether a job on the active terrain mesh can start, saying why not: the engine is there, in
    Object Mode, a mesh is active, no other job runs."""
    if not _engine_poll(cls):
        return False
    if context.mode != "OBJECT":
        cls.poll_message_set(object_mode)
        return False
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        cls.poll_message_set(select_mesh)
        return False
    if engine.running_jobs():
        cls.poll_message_set(busy)
        return False
    return True


class ATOLL_OT_erode(_BackgroundJob, bpy.types.Operator):
    """Erode the active mesh (an Atoll island or any terrain mesh) with particles in air and water \
(thesis ch. 5). Runs in the background with a progress in the status bar; Esc cancels"""

    bl_idname = "atoll.erode"
    bl_label = "Erode"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        **erosion_parameters(for_operator=True),
        # the preset whose values the parameters hold (a redo that changes the preset reloads them)
        "loaded_preset": StringProperty(options={"HIDDEN", "SKIP_SAVE"}),
    }

    @classmethod
    def poll(cls, context):
        return _terrain_job_poll(
            cls,
            context,
            "Switch to Object Mode to erode",
            "Select a mesh to erode: an Atoll island or any terrain mesh",
            "An erosion is already running (Esc cancels it)",
        )

    def _sync_from_scene(self, context):
        """Parameters not set on this call come from the sidebar (``scene.atoll_erosion``), or from
        the preset when the call names another preset than the sidebar's; a redo that changed
        the preset reloads that preset's values."""
        settings = getattr(context.scene, "atoll_erosion", None)
        is_set = self.properties.is_property_set
        if settings is not None:
            if not is_set("preset"):
                self.preset = settings.preset
            own = erosion_preset_values(self.preset) if self.preset != settings.preset else {}
            for name in EROSION_PARAMETER_NAMES:
                if name != "preset" and not is_set(name):
                    setattr(self, name, own[name] if name in own else getattr(settings, name))
        if self.loaded_preset and self.loaded_preset != self.preset:
            values = erosion_preset_values(self.preset)
            for name in PRESET_PARAMETER_NAMES:
                setattr(self, name, values[name])
        self.loaded_preset = self.preset

    def _plan(self, context):
        return erosion_build.plan_erosion(context, context.active_object, erosion_values(self), export_directory(context))

    def _plan_or_report(self, context):
        try:
            return self._plan(context)
        except ValueError as err:  # ErosionInputError, atoll.SceneError and the engine's other refusals
            self.report({"ERROR"}, str(err))
        except MemoryError:
            self.report({"ERROR"}, "Not enough memory to sample this mesh; lower the resolution")
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
        return None

    def _new_job(self, context, plan):
        return engine.get().jobs.ErosionJob(plan.inputs, worker=use_worker_process(context))

    def invoke(self, context, event):
        self._sync_from_scene(context)
        if not has_event_loop(context):  # no events would ever reach modal(): run it here
            return self.execute(context)
        plan = self._plan_or_report(context)
        if plan is None:
            return {"CANCELLED"}
        try:
            self._job = self._new_job(context, plan).start()
        except Exception as err:  # the worker process cannot start
            self.report({"ERROR"}, f"Erosion failed: {err}")
            return {"CANCELLED"}
        self._erosion_plan = plan
        return self._begin_modal(context, STATUS_FORMAT.format(percent=0))

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._job.cancel()  # returns at once; the run stops on its own and is dropped
            self._end_modal(context)
            self.report({"INFO"}, "Erosion cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":  # any timer: polling the job is cheap (events carry no timer id)
            return {"PASS_THROUGH"}
        done, progress = self._job.poll()
        if not done:
            _set_status(context, STATUS_FORMAT.format(percent=int(100.0 * progress)))
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        return self.finish(context, self._erosion_plan, self._job)

    def execute(self, context):
        self._sync_from_scene(context)
        plan = self._plan_or_report(context)
        if plan is None:
            return {"CANCELLED"}
        job = self._new_job(context, plan)
        try:
            job.run()
        except Exception as err:  # kept by the job, which finish() reports; or it could not start
            if not job.done:
                self.report({"ERROR"}, f"Erosion failed: {err}")
                return {"CANCELLED"}
        return self.finish(context, plan, job)

    def finish(self, context, plan, job):
        """Report a job that has ended and, if it succeeded, write its result into the file."""
        atoll = engine.get()
        try:
            outcome = job.result()
        except Exception as err:
            if isinstance(err, atoll.Cancelled):
                self.report({"INFO"}, "Erosion cancelled")
            elif isinstance(err, ValueError):  # atoll.SceneError
                self.report({"ERROR"}, f"Erosion: {atoll.erosion_spec.explain_flow_error(err)}")
            elif isinstance(err, MemoryError):
                self.report({"ERROR"}, "Erosion: not enough memory; lower the resolution or the voxel cells")
            else:
                self.report({"ERROR"}, f"Erosion failed: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        source = bpy.data.objects.get(plan.source_name)
        try:
            prepared = erosion_build.prepare_result(plan, outcome, source.data if source is not None else None)
        except ValueError as err:  # a result that cannot be used (a mesh turned inside out): nothing changes
            self.report({"ERROR"}, f"Erosion refused: {err}")
            return {"CANCELLED"}
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll could not read the erosion: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        try:
            erosion_build.apply_erosion(context, plan, prepared)
            exaggeration.show(context.scene)
            if plan.mode == "REPLACE" and source is not None and scene_build.SCENE_PROPERTY in source:
                erosion_stack.record_step(source, plan.values)  # an island: rebuilt with its erosions
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll could not write the erosion: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        balance = atoll.erosion_spec.balance_text(prepared.report)
        settings = getattr(context.scene, "atoll_erosion", None)
        if settings is not None:
            settings.last_balance = balance
        for warning in prepared.warnings:
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, f"{balance} ({plan.scale_note})" if plan.scale_note else balance)
        return {"FINISHED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_erosion_parameters(layout, self)


class ATOLL_OT_add_currents_layer(bpy.types.Operator):
    """Add an empty 'currents' layer to the Atoll Sketch: strokes drawn on it guide the water in Erode"""

    bl_idname = "atoll.add_currents_layer"
    bl_label = "Add Currents Layer"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not _engine_poll(cls):
            return False
        obj = sketch.find_flow_sketch(context) or sketch.find_sketch(context)
        if obj is None:
            cls.poll_message_set("Create the Atoll Sketch first (New Island Sketch)")
            return False
        currents = sketch.layers().CURRENTS_LAYER
        if obj.data.layers.get(currents) is not None:
            cls.poll_message_set(f"'{obj.name}' already has a '{currents}' layer")
            return False
        return True

    def execute(self, context):
        obj = sketch.find_flow_sketch(context) or sketch.find_sketch(context)
        currents = sketch.layers().CURRENTS_LAYER
        try:
            sketch.ensure_flow_layer(obj, currents, context.scene.frame_current)
        except Exception as err:
            self.report({"ERROR"}, f"Cannot add the layer: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        self.report(
            {"INFO"},
            f"Added the '{currents}' layer to '{obj.name}': " "draw water currents on it, then Erode with Flow: Sketch Layers",
        )
        return {"FINISHED"}


# --------------------------------------------------------------------------------------
# Ecosystem
# --------------------------------------------------------------------------------------

ECOSYSTEM_STATUS_FORMAT = "Atoll: growing the ecosystem… {percent} % (Esc to cancel)"


def ecosystem_job(plan, worker=False):
    """An ``atoll.jobs.EcosystemJob`` running ``atoll.run_ecosystem`` on *plan*'s plain inputs (in
    the worker process with *worker*); its outcome's result is the EcosystemResult (an
    ``EcosystemData`` from the worker)."""
    atoll = engine.load()
    spec = atoll.ecosystem.EcosystemInputs(plan.scene, plan.height, plan.origin, plan.cell_size, mask=plan.mask)
    return atoll.jobs.EcosystemJob(spec, worker=worker)


class ATOLL_OT_grow_ecosystem(_BackgroundJob, bpy.types.Operator):
    """Grow environmental objects (corals, reefs, sand, trees ...) on the active mesh (an Atoll island \
or any terrain mesh) where they fit best (thesis ch. 3), going on from the objects of the previous run as \
they are now. Runs in the background; Esc cancels"""

    bl_idname = "atoll.grow_ecosystem"
    bl_label = "Grow Ecosystem"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = ecosystem_parameters(for_operator=True)

    @classmethod
    def poll(cls, context):
        return _terrain_job_poll(
            cls,
            context,
            "Switch to Object Mode to grow an ecosystem",
            "Select a terrain mesh: an Atoll island or any mesh",
            "A job is already running (Esc cancels it)",
        )

    def _sync_from_scene(self, context):
        """Take the sidebar values (``scene.atoll_ecosystem``) for every parameter not set on this call."""
        settings = getattr(context.scene, "atoll_ecosystem", None)
        if settings is None:
            return
        for name in ECOSYSTEM_PARAMETER_NAMES:
            if not self.properties.is_property_set(name):
                setattr(self, name, getattr(settings, name))

    def _plan_or_report(self, context):
        events = event_values(getattr(context.scene, "atoll_ecosystem", None))
        try:
            return ecosystem_inputs.plan_ecosystem(context, context.active_object, ecosystem_values(self), events)
        except ValueError as err:  # EcosystemInputError, the terrain readers' refusals
            self.report({"ERROR"}, str(err))
        except MemoryError:
            self.report({"ERROR"}, "Not enough memory to sample this mesh; lower the resolution")
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll failed before changing the scene: {type(err).__name__}: {err}")
        return None

    def invoke(self, context, event):
        self._sync_from_scene(context)
        if not has_event_loop(context):  # no events would ever reach modal(): run it here
            return self.execute(context)
        plan = self._plan_or_report(context)
        if plan is None:
            return {"CANCELLED"}
        try:
            self._job = ecosystem_job(plan, use_worker_process(context)).start()
        except Exception as err:  # the worker process cannot start
            self.report({"ERROR"}, f"Ecosystem failed: {err}")
            return {"CANCELLED"}
        self._ecosystem_plan = plan
        return self._begin_modal(context, ECOSYSTEM_STATUS_FORMAT.format(percent=0))

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._job.cancel()  # returns at once; the run stops between two iterations and is dropped
            self._end_modal(context)
            self.report({"INFO"}, "Ecosystem cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        done, progress = self._job.poll()
        if not done:
            _set_status(context, ECOSYSTEM_STATUS_FORMAT.format(percent=int(100.0 * progress)))
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        return self.finish(context, self._ecosystem_plan, self._job)

    def execute(self, context):
        self._sync_from_scene(context)
        plan = self._plan_or_report(context)
        if plan is None:
            return {"CANCELLED"}
        try:
            job = ecosystem_job(plan, use_worker_process(context))
        except Exception as err:
            self.report({"ERROR"}, f"Ecosystem failed: {err}")
            return {"CANCELLED"}
        try:
            job.run()
        except Exception as err:  # kept by the job, which finish() reports; or it could not start
            if not job.done:
                self.report({"ERROR"}, f"Ecosystem failed: {err}")
                return {"CANCELLED"}
        return self.finish(context, plan, job)

    def finish(self, context, plan, job):
        """Report a job that has ended and, if it succeeded, write its result into the file."""
        atoll = engine.get()
        try:
            outcome = job.result()
        except Exception as err:
            if isinstance(err, atoll.Cancelled):
                self.report({"INFO"}, "Ecosystem cancelled")
            elif isinstance(err, ValueError):  # atoll.SceneError: names the section's field
                self.report({"ERROR"}, f"Ecosystem ({plan.definitions_note}): {ecosystem_inputs.explain_error(plan, err)}")
            elif isinstance(err, MemoryError):
                self.report({"ERROR"}, "Ecosystem: not enough memory; lower the resolution")
            else:
                self.report({"ERROR"}, f"Ecosystem failed: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        settings = getattr(context.scene, "atoll_ecosystem", None)
        try:
            source = bpy.data.objects.get(plan.source_name)
            terrain = source is not None and source.type == "MESH"  # gone: objects only
            prepared = ecosystem_build.prepare_result(plan, outcome.result, attributes=terrain)
            show = bool(settings.show_materials) if settings is not None else False
            ecosystem_build.apply_ecosystem(context, plan, prepared, show_materials=show)
            exaggeration.show(context.scene)
        except Exception as err:
            traceback.print_exc()
            self.report({"ERROR"}, f"Atoll could not write the ecosystem: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        if settings is not None:
            settings.last_summary = prepared.summary
        self.report({"INFO"}, f"Ecosystem: {prepared.summary} ({outcome.seconds:.1f} s)")
        return {"FINISHED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_ecosystem_parameters(layout, self)


class ATOLL_OT_add_fitness_mask(bpy.types.Operator):
    """Add the fitness mask 'eco_mask' to the active mesh: a vertex attribute, 1 everywhere (objects spawn \
as without a mask); set it towards 0 where nothing may spawn, in Edit Mode with Mesh > Set Attribute"""

    bl_idname = "atoll.add_fitness_mask"
    bl_label = "Add Fitness Mask"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            cls.poll_message_set("Select the terrain mesh")
            return False
        if context.mode != "OBJECT":
            cls.poll_message_set("Switch to Object Mode to add the mask")
            return False
        if ecosystem_build.has_fitness_mask(obj):
            cls.poll_message_set(f"'{obj.name}' has a fitness mask ('{ecosystem_build.MASK_ATTRIBUTE}') already")
            return False
        return True

    def execute(self, context):
        obj = context.active_object
        try:
            replaced = ecosystem_build.add_fitness_mask(obj)
        except Exception as err:
            self.report({"ERROR"}, f"Cannot add the fitness mask: {type(err).__name__}: {err}")
            return {"CANCELLED"}
        if replaced:
            self.report({"WARNING"}, f"Replaced '{ecosystem_build.MASK_ATTRIBUTE}' of '{obj.name}', a {replaced} attribute")
        with contextlib.suppress(Exception):  # no window (background): stay in Object Mode
            if bpy.ops.object.mode_set.poll():
                bpy.ops.object.mode_set(mode="EDIT")
        self.report(
            {"INFO"},
            f"Added the fitness mask '{ecosystem_build.MASK_ATTRIBUTE}' (1 everywhere) to '{obj.name}': select where "
            "nothing may spawn and set it to 0 with Mesh > Set Attribute, then Grow Ecosystem in Object Mode",
        )
        return {"FINISHED"}


def _ecosystem_settings_poll(cls, context):
    if getattr(context.scene, "atoll_ecosystem", None) is None:
        cls.poll_message_set("The Atoll add-on is not registered in this scene")
        return False
    return True


class ATOLL_OT_add_ecosystem_event(bpy.types.Operator):
    """Add a geomorphic event to the ecosystem (a change of the water level, a subsidence, a storm, a change of \
temperature), starting when the last run ended"""

    bl_idname = "atoll.add_ecosystem_event"
    bl_label = "Add Event"
    bl_options = {"REGISTER", "UNDO"}

    kind: EnumProperty(
        name="Kind",
        items=[(kind, label, description) for kind, label, description, _ in ecosystem_inputs.EVENT_KINDS],
        default="WATER_LEVEL",
    )

    @classmethod
    def poll(cls, context):
        return _ecosystem_settings_poll(cls, context)

    def execute(self, context):
        settings = context.scene.atoll_ecosystem
        collection = ecosystem_build.find_collection(context.scene)
        start = ecosystem_inputs.previous_end_time(collection) if collection is not None else 0.0
        event = settings.events.add()
        event.kind = self.kind
        event.start = event.end = start
        obj = context.active_object
        if obj is not None and obj.type == "MESH":  # storms and subsidences start at the terrain's centre
            corners = [obj.matrix_world @ Vector(corner) for corner in obj.bound_box]
            event.centre = (sum(c.x for c in corners) / 8.0, sum(c.y for c in corners) / 8.0)
        settings.active_event = len(settings.events) - 1
        return {"FINISHED"}


class ATOLL_OT_remove_ecosystem_event(bpy.types.Operator):
    """Remove the selected geomorphic event"""

    bl_idname = "atoll.remove_ecosystem_event"
    bl_label = "Remove Event"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not _ecosystem_settings_poll(cls, context):
            return False
        settings = context.scene.atoll_ecosystem
        if not 0 <= settings.active_event < len(settings.events):
            cls.poll_message_set("Select an event in the list")
            return False
        return True

    def execute(self, context):
        settings = context.scene.atoll_ecosystem
        settings.events.remove(settings.active_event)
        settings.active_event = max(0, min(settings.active_event, len(settings.events) - 1))
        return {"FINISHED"}


CLASSES = [
    ATOLL_OT_new_island_sketch,
    ATOLL_OT_island_from_sketch,
    ATOLL_OT_export_island,
    ATOLL_OT_erode,
    ATOLL_OT_add_currents_layer,
    ATOLL_OT_grow_ecosystem,
    ATOLL_OT_add_fitness_mask,
    ATOLL_OT_add_ecosystem_event,
    ATOLL_OT_remove_ecosystem_event,
    ATOLL_UL_ecosystem_events,  # a UI list: it registers with the operators (panel.CLASSES holds panels)
]
