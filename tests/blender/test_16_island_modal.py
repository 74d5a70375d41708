"""Island from Sketch in the background: a progress in the status bar, Esc cancels and leaves the
scene as it was, and the file is written only when the run has ended (addon/ui/ops.py)."""

import types

import bpy
import pytest
from gp_tools import FakeWindowManager, event, snapshot

from addon import scene_build
from addon.ui import ops, props

OPERATOR = ops.ATOLL_OT_island_from_sketch


class _Operator(types.SimpleNamespace):
    """The operator's own invoke/modal/execute on a stand-in instance (the bpy module has no
    events, and calls execute for INVOKE_DEFAULT)."""

    invoke = OPERATOR.invoke
    modal = OPERATOR.modal
    execute = OPERATOR.execute
    cancel = OPERATOR.cancel
    _sync_from_scene = OPERATOR._sync_from_scene
    _start_modal = OPERATOR._start_modal
    _end_modal = OPERATOR._end_modal
    _begin_modal = OPERATOR._begin_modal
    _write = OPERATOR._write

    def __init__(self, **values):
        settings = bpy.context.scene.atoll
        super().__init__(reports=[], _timer=None, **{name: getattr(settings, name) for name in props.PARAMETER_NAMES})
        self.reapply_erosions = True
        self.__dict__.update(values)
        self.properties = types.SimpleNamespace(is_property_set=lambda name: name in values)

    def report(self, kind, message):
        self.reports.append((kind, message))


def _context():
    status = []
    context = types.SimpleNamespace(
        window=object(),
        window_manager=FakeWindowManager(),
        scene=bpy.context.scene,
        view_layer=bpy.context.view_layer,
        active_object=bpy.context.active_object,
        selected_objects=list(bpy.context.selected_objects),
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
        workspace=types.SimpleNamespace(status_text_set=status.append),
    )
    return context, status


@pytest.fixture
def with_events(monkeypatch):
    monkeypatch.setattr(ops, "has_event_loop", lambda context: True)


def test_escape_cancels_a_large_island_and_changes_nothing(sketch_object, with_events, atoll):
    context, status = _context()
    before = snapshot()
    fake = _Operator(resolution=4096)
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    wm = context.window_manager
    assert wm.handlers == [fake] and wm.timers[0].time_step == pytest.approx(0.1)
    assert status == [ops.ISLAND_STATUS_FORMAT.format(percent=0)]
    assert fake.modal(context, event("MOUSEMOVE")) == {"PASS_THROUGH"}
    assert fake.modal(context, event("ESC", "PRESS")) == {"CANCELLED"}
    assert wm.removed == wm.timers and status[-1] is None
    assert fake.reports == [({"INFO"}, "Island from Sketch cancelled: the scene is unchanged")]
    assert fake._job.wait(30.0) and fake._job.cancelled
    assert snapshot() == before
    assert atoll.jobs.running_jobs() == []


def test_the_island_is_written_once_the_run_has_ended(sketch_object, with_events):
    context, status = _context()
    before = snapshot()
    fake = _Operator(resolution=64)
    assert fake.invoke(context, event("NOTHING")) == {"RUNNING_MODAL"}
    assert fake._job.wait(60.0)
    assert snapshot() == before  # nothing is written from the job's thread
    assert fake.modal(context, event("TIMER")) == {"RUNNING_MODAL"}
    assert status[-1] == "Atoll: writing the island mesh…"
    assert fake.modal(context, event("ESC", "PRESS")) != {"CANCELLED"}  # too late to cancel: the mesh is being written
    assert fake.modal(context, event("TIMER")) == {"FINISHED"}
    island = bpy.data.objects[scene_build.ISLAND_NAME]
    assert len(island.data.vertices) == 64 * 64 and status[-1] is None
    assert bpy.context.scene.atoll.last_stats.startswith("64×64")


def test_a_bad_sketch_is_reported_before_any_job_starts(sketch_object, with_events, atoll):
    sketch_object.data.layers["island"].frames[0].drawing.remove_strokes()
    context, status = _context()
    before = snapshot()
    fake = _Operator()
    assert fake.invoke(context, event("NOTHING")) == {"CANCELLED"}
    assert fake.reports[0][0] == {"ERROR"} and "Layer 'island'" in fake.reports[0][1]
    assert context.window_manager.handlers == [] and status == []
    assert atoll.jobs.running_jobs() == [] and snapshot() == before
