"""The erosion stack of an island: every Erode applied to an Atoll island in place is recorded
on it (the operator's values: preset and overrides), so that Island from Sketch can rebuild the
island from its sketch and apply the same erosions again, in order, and so that one step can be
removed (the island is made again from the scene it was built with, and the other steps re-run).

The stack is a JSON list in the island's custom property ``atoll_erosion_stack``; each step is
``{"values": {erosion parameter: value}}``. The runs are deterministic (same terrain, values and
seed give the same result), so a re-applied stack gives the terrain the steps gave.
"""

import json

import bpy

from . import engine, erosion_build

STACK_PROPERTY = "atoll_erosion_stack"


class StackError(ValueError):
    """A recorded step cannot be applied again; the message names the step and the reason."""


def steps_of(obj):
    """The recorded steps of *obj* (a list of ``{"values": {...}}``), [] without a stack."""
    text = obj.get(STACK_PROPERTY) if obj is not None else None
    if not text:
        return []
    try:
        steps = json.loads(str(text))
    except ValueError:
        return []
    return [step for step in steps if isinstance(step, dict) and isinstance(step.get("values"), dict)]


def set_steps(obj, steps):
    """Record *steps* on *obj* (none: the property is removed)."""
    if steps:
        obj[STACK_PROPERTY] = json.dumps(steps)
    elif STACK_PROPERTY in obj:
        del obj[STACK_PROPERTY]


def _plain(value):
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    try:
        return [_plain(v) for v in value]  # a vector property
    except TypeError:
        return str(value)


def record_step(obj, values):
    """Append one Erode's values (``ui.props.erosion_values``) to *obj*'s stack."""
    set_steps(obj, steps_of(obj) + [{"values": {name: _plain(v) for name, v in values.items()}}])


def step_summary(step):
    """ "rain, 200 × 2" for a step."""
    values = step["values"]
    return f"{values.get('preset', '?')}, {values.get('particles', '?')} × {values.get('iterations', '?')}"


def apply_step(context, obj, step, export_folder):
    """Run one recorded step on *obj* in the foreground and write it (its result replaces the
    terrain in place, as the Erode that recorded it did). Raises StackError naming the step."""
    values = dict(step["values"], result_mode="REPLACE", show_trajectories=False)
    summary = step_summary(step)
    try:
        plan = erosion_build.plan_erosion(context, obj, values, export_folder)
        outcome = engine.get().jobs.ErosionJob(plan.inputs).run()
        prepared = erosion_build.prepare_result(plan, outcome, obj.data)
        erosion_build.apply_erosion(context, plan, prepared)
    except ValueError as err:
        raise StackError(f"Erosion step '{summary}' cannot be applied again: {err}") from err
    return prepared


def apply_steps(context, obj, steps, export_folder):
    """Apply *steps* to *obj* in order and record them as its stack; returns the mass balance of
    the last one ('' for none). Raises StackError at the first step that fails (the steps before
    it stay applied and recorded)."""
    done = []
    balance = ""
    try:
        for step in steps:
            prepared = apply_step(context, obj, step, export_folder)
            done.append(step)
            balance = engine.get().erosion_spec.balance_text(prepared.report)
    finally:
        set_steps(obj, done)
    return balance


def island_of_stack(context):
    """The active object when it is an Atoll island with a stack, else None."""
    obj = getattr(context, "active_object", None)
    return obj if obj is not None and obj.type == "MESH" and steps_of(obj) else None


def sketch_of(island):
    """The sketch whose last Island from Sketch made *island*, or None."""
    for obj in bpy.data.objects:
        if obj.get("atoll_island") == island:
            return obj
    return None
