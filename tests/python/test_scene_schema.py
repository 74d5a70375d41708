"""docs/scene.schema.json, the JSON Schema (draft 2020-12) of the scene document, against the readers.

The readers (native/src/io/scene/*.cpp, native/src/io/ErosionParamsJson.cpp) define what a scene
is; the schema describes them for editors and other tools. It may be looser than the engine (it
does not check that rings nest, that depths stay within the photic depth, or the sample, voxel and
memory budgets), but it must never refuse a document the engine accepts. So:

- the schema is a valid draft 2020-12 schema, every object in it is closed and every number says
  what it is;
- the built-in default scene, every whole scene document among the ```json examples of docs/*.md
  and every preset (against #/$defs/erosionPreset) validate;
- every scene of tests/fuzz/corpus/{scene,erosion,island} that `atoll validate` accepts validates,
  and so do a set of documents the engine accepts that use its less obvious rules (null for a
  default, overrides of a preset's emitter without a kind);
- documents the engine refuses for a structural reason are refused by the schema too;
- the keys of every object and the values of every enum are those the engine names in its own
  error messages, so a key added to a reader fails here until the schema has it.

Environment: ATOLL_CLI, the CLI (default: $ATOLL_BUILD_DIR/bin/atoll, build/bin/atoll); the tests
that need it are skipped when it is not built.
"""

import copy
import glob
import json
import os
import re
import subprocess

import pytest

jsonschema = pytest.importorskip("jsonschema", reason="needs jsonschema>=4.17, which scripts/setup.sh installs")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("ATOLL_BUILD_DIR", os.path.join(ROOT, "build"))
CLI = os.path.join(ROOT, os.environ.get("ATOLL_CLI", os.path.join(BUILD, "bin", "atoll")))  # relative to the repository
SCHEMA_PATH = os.path.join(ROOT, "docs", "scene.schema.json")
PRESETS = sorted(glob.glob(os.path.join(ROOT, "presets", "erosion", "*.json")))
CORPUS = sorted(
    p for d in ("scene", "erosion", "island") for p in glob.glob(os.path.join(ROOT, "tests", "fuzz", "corpus", d, "*.json"))
)
ENVELOPE = {"schema", "version", "seed"}
SECTIONS = {"island", "erosion", "ecosystem"}
UNKNOWN = "zz_not_a_key"

with open(SCHEMA_PATH, encoding="utf-8") as f:
    SCHEMA = json.load(f)
DEFS = SCHEMA["$defs"]
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
PRESET_VALIDATOR = jsonschema.Draft202012Validator({"$ref": "#/$defs/erosionPreset", "$defs": DEFS})

needs_cli = pytest.mark.skipif(not os.access(CLI, os.X_OK), reason=f"the CLI is not built ({CLI})")


def rel(path):
    return os.path.relpath(path, ROOT)


def schema_errors(doc, validator=VALIDATOR):
    """The schema's complaints about `doc`, one line each, with the JSON path of the value."""
    return [f"{'/'.join(map(str, e.absolute_path)) or '<document>'}: {e.message}" for e in validator.iter_errors(doc)]


def engine(doc_or_path, tmp_path=None):
    """`atoll validate` on a file or a document: (accepted, stderr)."""
    path = doc_or_path
    if not isinstance(doc_or_path, str):
        path = str(tmp_path / "scene.json")
        with open(path, "w", encoding="utf-8") as f:
            json.dump(doc_or_path, f)
    run = subprocess.run([CLI, "validate", path], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode in (0, 2), f"atoll validate {path} exited {run.returncode}: {run.stderr}"
    return run.returncode == 0, run.stderr.strip()


def engine_message(doc, tmp_path):
    accepted, message = engine(doc, tmp_path)
    assert not accepted, "the engine accepted a document meant to be refused"
    return message


@pytest.fixture(scope="module")
def default_scene():
    if not os.access(CLI, os.X_OK):
        pytest.skip(f"the CLI is not built ({CLI})")
    run = subprocess.run([CLI, "scene", "--default"], capture_output=True, text=True, timeout=60, check=True)
    return json.loads(run.stdout)


# ------------------------------------------------------------------------------ the schema itself


def test_schema_is_a_valid_draft_2020_12_schema():
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert "erosionPreset" in DEFS
    for shared in ("terrain", "emitter", "flow", "parameters"):  # one definition for scenes and presets
        assert shared in DEFS


def _subschemas(node, path="#"):
    """Every schema object of the document with its JSON pointer (not the values of const / enum)."""
    if isinstance(node, dict):
        yield path, node
        for key, value in node.items():
            if key in ("const", "enum", "description", "default", "examples"):
                continue
            if key in ("properties", "$defs"):
                for name, sub in value.items():
                    yield from _subschemas(sub, f"{path}/{key}/{name}")
            else:
                yield from _subschemas(value, f"{path}/{key}")
    elif isinstance(node, list):
        for k, value in enumerate(node):
            yield from _subschemas(value, f"{path}/{k}")


def test_every_object_is_closed_and_every_number_described():
    """The readers refuse unknown keys everywhere: so does every object the schema defines. (The
    kind dispatchers, emitter and flowMedium, are closed by the definition of each kind; the
    conditions of if / contains / not only test values.)"""
    for pointer, node in _subschemas(SCHEMA):
        types = node.get("type") if isinstance(node.get("type"), list) else [node.get("type")]
        condition = re.search(r"/(if|contains|not)(/|$)", pointer)
        if "properties" in node and not condition:
            dispatcher = any("then" in branch for branch in node.get("allOf", []))
            assert dispatcher or node.get("additionalProperties") is False, f"{pointer} is not closed"
        if ("number" in types or "integer" in types) and not condition:
            assert node.get("description"), f"{pointer}: a number without a description"


# ------------------------------------------------------------------------------ documents that must validate


def test_the_default_scene_validates(default_scene):
    assert schema_errors(default_scene) == []


def test_the_python_default_scene_validates():
    try:
        import atoll
    except ImportError as e:  # the extension is not built
        pytest.skip(f"atoll is not importable: {e}")
    assert schema_errors(atoll.default_scene()) == []


def _doc_examples():
    """The ```json blocks of docs/*.md that are whole scene documents (fragments and templates with
    placeholders are not JSON, or have keys a document does not have)."""
    found = []
    for md in sorted(glob.glob(os.path.join(ROOT, "docs", "*.md"))):
        with open(md, encoding="utf-8") as f:
            text = f.read()
        for m in re.finditer(r"```json[^\n]*\n(.*?)```", text, re.S):
            try:
                doc = json.loads(m.group(1))
            except ValueError:
                continue
            if isinstance(doc, dict) and doc and set(doc) <= ENVELOPE | SECTIONS and set(doc) & SECTIONS:
                found.append(pytest.param(doc, id=f"{rel(md)}:{text[: m.start()].count(chr(10)) + 1}"))
    return found


DOC_EXAMPLES = _doc_examples()


def test_the_docs_have_scene_examples():
    assert len(DOC_EXAMPLES) >= 1, "no ```json block of docs/*.md is a whole scene document"


@pytest.mark.parametrize("doc", DOC_EXAMPLES)
def test_doc_examples_validate(doc):
    assert schema_errors(doc) == []


@pytest.mark.parametrize("path", PRESETS, ids=[os.path.basename(p) for p in PRESETS])
def test_presets_validate_as_erosion_presets(path):
    with open(path, encoding="utf-8") as f:
        preset = json.load(f)
    assert schema_errors(preset, PRESET_VALIDATOR) == []
    assert preset["name"] == os.path.splitext(os.path.basename(path))[0]


def test_the_preset_names_are_the_presets():
    assert PRESETS, "no preset in presets/erosion"
    names = [os.path.splitext(os.path.basename(p))[0] for p in PRESETS]
    assert sorted(DEFS["erosionSection"]["properties"]["preset"]["enum"]) == names


def test_resolved_sections_validate_as_erosion_presets():
    """A scene's erosion section with its overrides applied has the shape of a preset."""
    try:
        import atoll
    except ImportError as e:
        pytest.skip(f"atoll is not importable: {e}")
    resolved = 0
    for path in CORPUS:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        if "erosion" not in doc:
            continue
        try:
            section = atoll.resolve_erosion(doc)
        except Exception:  # refused: test_corpus_scenes_the_engine_accepts_validate has it
            continue
        assert schema_errors(section, PRESET_VALIDATOR) == [], rel(path)
        resolved += 1
    assert resolved > 0


# ------------------------------------------------------------------------------ agreement with the engine


@needs_cli
@pytest.mark.parametrize("path", CORPUS, ids=[rel(p) for p in CORPUS])
def test_corpus_scenes_the_engine_accepts_validate(path):
    accepted, message = engine(path)
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    if not accepted:
        return  # refused by the engine: the schema may refuse it or, looser, accept it
    assert schema_errors(doc) == [], f"the engine accepts {rel(path)}, the schema refuses it"


def test_the_corpus_is_there():
    assert len(CORPUS) >= 3


def _patched(mutate):
    def make(default):
        doc = copy.deepcopy(default)
        mutate(doc)
        return doc

    return make


def _erosion(section):
    return lambda default: {"schema": "atoll.scene", "version": 2, "erosion": section}


def _set(path, value):
    """Sets doc[path...] = value, path a tuple of keys and indices."""

    def mutate(doc):
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return _patched(mutate)


# Documents the engine accepts through its less obvious rules: the schema must accept them too.
ACCEPTED = {
    "island_only_no_envelope": lambda d: {"island": d["island"]},
    "envelope_nulls": lambda d: {**d, "schema": None, "version": None, "seed": None},
    "largest_seed": _set(("seed",), 2**64 - 1),
    "version_1": _set(("version",), 1),
    "island_nulls": _patched(lambda d: d["island"].update(center=None, wind=None, resistance=None, coral=None, grid=None)),
    "island_member_nulls": _patched(
        lambda d: (
            d["island"]["rings"][0].update(closed=None),
            d["island"]["resistance"].update(reef=None),
            d["island"]["coral"].update(enabled=None, smoothness=None),
            d["island"]["wind"][0].update(width=None, strength=None),
        )
    ),
    "grid_scalars": _set(("island", "grid"), {"resolution": 64, "size": 2500.0, "center": [0.0, 0.0]}),
    "no_wind": _set(("island", "wind"), []),
    "erosion_empty": _erosion({}),
    "erosion_nulls": _erosion(
        {
            "particle": {"radius": None},
            "air": None,
            "seed": None,
            "particles": None,
            "flow": {"air": None},
            "terrain": {"cells": None, "representation": None, "initial": None, "cell_size": None},
            "emitter": {"area": None},
        }
    ),
    "emitter_override_without_kind": _erosion({"emitter": {"altitude": 5.0}}),
    "source_kind_of_the_preset_without_position": _erosion({"preset": "river", "emitter": {"kind": "source"}}),
    "flow_kinds": _erosion(
        {
            "flow": {
                "air": {"kind": "uniform", "velocity": [1, 0, 0], "refresh_every": 2},
                "water": {"kind": "none", "refresh_every": None},
            }
        }
    ),
    "flow_stroke_nulls": _erosion(
        {
            "flow": {
                "air": {
                    "kind": "strokes",
                    "strokes": [{"points": [[0, 0, 10], [100, 100, 10]], "width": None, "speed": None}],
                    "vertical_width": None,
                }
            }
        }
    ),
    "stable_fluids": _erosion(
        {"flow": {"water": {"kind": "stable_fluids", "inflow": [1, 0, 0], "cells": [8, 8, 4], "steps": 5}}}
    ),
    "control_run": _erosion({"particles": 0, "iterations": 0, "seed": 2**64 - 1}),
    "voxel_kind": _erosion({"terrain": {"representation": "density_voxels", "cells": [40, 40, 20], "initial": "cliff"}}),
}


@needs_cli
@pytest.mark.parametrize("name", sorted(ACCEPTED))
def test_documents_the_engine_accepts_validate(name, default_scene, tmp_path):
    doc = ACCEPTED[name](default_scene)
    accepted, message = engine(doc, tmp_path)
    assert accepted, f"the engine refuses the '{name}' case: {message}"
    assert schema_errors(doc) == []


# Documents the engine refuses for a structural reason, with the path its message names: the
# schema refuses them too.
REFUSED = {
    "unknown_section": (lambda d: {**d, "eroison": {"preset": "rain"}}, "eroison"),
    "dollar_schema": (lambda d: {"$schema": "./docs/scene.schema.json", **d}, "$schema"),
    "wrong_schema": (_set(("schema",), "atoll.island"), "schema"),
    "version_99": (_set(("version",), 99), "version"),
    "negative_seed": (_set(("seed",), -1), "seed"),
    "unknown_island_key": (_set(("island", "colour"), "blue"), "island.colour"),
    "unknown_coral_key": (_set(("island", "coral", "depth"), 3.0), "island.coral.depth"),
    "string_for_a_number": (_set(("island", "water_level"), "0"), "island.water_level"),
    "string_for_an_integer": (_erosion({"particles": "100"}), "erosion.particles"),
    "ring_region_that_does_not_exist": (_set(("island", "rings", 1, "region"), "lagoons"), "island.rings[1].region"),
    "ring_given_twice": (
        _patched(lambda d: d["island"]["rings"].append(copy.deepcopy(d["island"]["rings"][0]))),
        "island.rings[5].region",
    ),
    "island_without_profile": (_patched(lambda d: d["island"].pop("profile")), "island.profile"),
    "island_null": (_set(("island",), None), "island"),
    "unknown_erosion_key": (_erosion({"particle_count": 10}), "erosion.particle_count"),
    "unknown_representation": (_erosion({"terrain": {"representation": "voxels"}}), "erosion.terrain.representation"),
    "unknown_emitter_kind": (_erosion({"emitter": {"kind": "drizzle"}}), "erosion.emitter.kind"),
    "key_of_another_emitter_kind": (_erosion({"emitter": {"kind": "rain", "band": 3.0}}), "erosion.emitter.band"),
    "unknown_flow_key": (
        _erosion({"flow": {"air": {"kind": "uniform", "velocity": [1, 0, 0], "gust": 2}}}),
        "erosion.flow.air.gust",
    ),
    "flow_null": (_erosion({"flow": None}), "erosion.flow"),
}


@needs_cli
@pytest.mark.parametrize("name", sorted(REFUSED))
def test_structural_refusals_are_refused_by_the_schema(name, default_scene, tmp_path):
    make, field = REFUSED[name]
    doc = make(default_scene)
    message = engine_message(doc, tmp_path)
    assert f"error in scene: {field}" in message, message  # refused for this reason, not another
    assert schema_errors(doc), f"the engine refuses '{name}' ({message}), the schema accepts it"


# ------------------------------------------------------------------------------ keys and enums, as the readers name them


def _at(pointer):
    node = SCHEMA
    for part in pointer.strip("#/").split("/"):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def _names(text):
    """'a, b, c' or 'a, b or c' as a set."""
    return {n.strip() for n in re.split(r",|\bor\b", text) if n.strip()}


def _listed(pattern, message):
    m = re.search(pattern, message)
    assert m, f"the engine's message no longer lists its values ({pattern!r}): {message}"
    return _names(m.group(1))


# (where to add an unknown key, the schema object that must have the same keys)
def _island_key(*path):
    return _set(("island", *path, UNKNOWN), 1)


EMITTER_KINDS = ("rain", "source", "coast", "surface", "stroke")
FLOW_KINDS = ("none", "uniform", "meander", "strokes", "terrain_wind", "stable_fluids", "vdb")
KEYS = {
    "island": (_island_key(), "#/$defs/island"),
    "island.rings[0]": (_island_key("rings", 0), "#/$defs/ring"),
    "island.profile": (_island_key("profile"), "#/$defs/island/properties/profile"),
    "island.wind[0]": (_island_key("wind", 0), "#/$defs/island/properties/wind/items"),
    "island.resistance": (_island_key("resistance"), "#/$defs/island/properties/resistance"),
    "island.coral": (_island_key("coral"), "#/$defs/island/properties/coral"),
    "island.grid": (_island_key("grid"), "#/$defs/island/properties/grid"),
    "erosion": (_erosion({UNKNOWN: 1}), "#/$defs/erosionSection"),
    "erosion.terrain": (_erosion({"terrain": {UNKNOWN: 1}}), "#/$defs/terrain"),
    "erosion.flow": (_erosion({"flow": {UNKNOWN: 1}}), "#/$defs/flow"),
    "erosion.particle": (_erosion({"particle": {UNKNOWN: 1}}), "#/$defs/parameters/properties/particle"),
    "erosion.air": (_erosion({"air": {UNKNOWN: 1}}), "#/$defs/parameters/properties/air"),
    "erosion.water": (_erosion({"water": {UNKNOWN: 1}}), "#/$defs/parameters/properties/water"),
    **{f"emitter {k}": (_erosion({"emitter": {"kind": k, UNKNOWN: 1}}), f"#/$defs/emitter_{k}") for k in EMITTER_KINDS},
    **{f"flow {k}": (_erosion({"flow": {"air": {"kind": k, UNKNOWN: 1}}}), f"#/$defs/flow_{k}") for k in FLOW_KINDS},
    "flow strokes[0]": (
        _erosion({"flow": {"air": {"kind": "strokes", "strokes": [{UNKNOWN: 1}]}}}),
        "#/$defs/flow_strokes/properties/strokes/items",
    ),
    "flow scales[0]": (
        _erosion({"flow": {"air": {"kind": "terrain_wind", "scales": [{UNKNOWN: 1}]}}}),
        "#/$defs/flow_terrain_wind/properties/scales/items",
    ),
}


@needs_cli
def test_the_envelope_keys_are_the_readers(default_scene, tmp_path):
    message = engine_message({**default_scene, UNKNOWN: 1}, tmp_path)
    assert _listed(r"\(known: ([^)]*)\)", message) == set(SCHEMA["properties"]) == ENVELOPE | SECTIONS


@needs_cli
@pytest.mark.parametrize("where", sorted(KEYS))
def test_object_keys_are_the_readers(where, default_scene, tmp_path):
    make, pointer = KEYS[where]
    doc = make(default_scene)
    message = engine_message(doc, tmp_path)
    assert f".{UNKNOWN}: unknown key" in message, message
    known = _listed(r"known keys: ([^)]*)\)", message)
    schema_keys = set(_at(pointer)["properties"])
    if where.startswith("flow ") and "[" not in where:
        # refresh_every is taken off a medium's flow before its kind's keys are checked
        assert "refresh_every" in schema_keys
        schema_keys.discard("refresh_every")
    assert schema_keys == known, f"{where}: the reader knows {sorted(known)}, the schema {sorted(schema_keys)}"
    assert schema_errors(doc), f"the schema accepts an unknown key in {where}"


ENUMS = {
    "ring regions": (_set(("island", "rings", 0, "region"), UNKNOWN), r"\(use ([^)]*)\)", "#/$defs/ring/properties/region"),
    "presets": (_erosion({"preset": UNKNOWN}), r"\(known: ([^)]*)\)", "#/$defs/erosionSection/properties/preset"),
    "emitter kinds": (
        _erosion({"emitter": {"kind": UNKNOWN}}),
        r"is not an emitter \(([^)]*)\)",
        "#/$defs/emitter/properties/kind",
    ),
    "flow kinds": (
        _erosion({"flow": {"air": {"kind": UNKNOWN}}}),
        r"is not a flow \(([^)]*)\)",
        "#/$defs/flowMedium/properties/kind",
    ),
    "representations": (
        _erosion({"terrain": {"representation": UNKNOWN}}),
        r"is not one of ([a-z_, ]+)",
        "#/$defs/terrain/properties/representation",
    ),
}


@needs_cli
@pytest.mark.parametrize("name", sorted(ENUMS))
def test_enums_are_the_readers(name, default_scene, tmp_path):
    make, pattern, pointer = ENUMS[name]
    message = engine_message(make(default_scene), tmp_path)
    listed = _listed(pattern, message)
    assert {v for v in _at(pointer)["enum"] if v is not None} == listed, message


@needs_cli
def test_initial_kinds_cover_the_readers(default_scene, tmp_path):
    """The height-field kinds the reader names are initial kinds of the schema (the voxel kinds,
    which no message lists, are checked by the presets that use them)."""
    message = engine_message(_erosion({"terrain": {"initial": UNKNOWN}})(default_scene), tmp_path)
    listed = _listed(r"is not a height field \(known: ([^)]*)\)", message)
    assert listed <= set(_at("#/$defs/terrain/properties/initial")["enum"]), message
