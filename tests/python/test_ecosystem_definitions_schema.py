"""docs/ecosystem-definitions.schema.json, the JSON Schema (draft 2020-12) of ecosystem definitions files.

The reader (native/src/io/EcosystemDefinitions.cpp) defines what a definitions file is; the schema
describes it for editors. It may be looser than the engine (it does not compile the expressions or
check that a deposited material exists), but:

- it is a valid draft 2020-12 schema, every object in it is closed and every number says what it is;
- the shipped library and the whole documents among the ```json examples of
  docs/ecosystem-definitions.md validate;
- documents the reader refuses for a structural reason are refused by the schema too;
- the keys of every object are those the reader allows (its allowKeys lists), so a key added to
  the reader fails here until the schema has it.
"""

import copy
import json
import os
import re

import pytest

jsonschema = pytest.importorskip("jsonschema", reason="needs jsonschema>=4.17, which scripts/setup.sh installs")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCHEMA_PATH = os.path.join(ROOT, "docs", "ecosystem-definitions.schema.json")
LIBRARY = os.path.join(ROOT, "presets", "ecosystem", "definitions.json")
DOC = os.path.join(ROOT, "docs", "ecosystem-definitions.md")
READER = os.path.join(ROOT, "native", "src", "io", "EcosystemDefinitions.cpp")

with open(SCHEMA_PATH, encoding="utf-8") as f:
    SCHEMA = json.load(f)
DEFS = SCHEMA["$defs"]
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def errors(doc):
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in VALIDATOR.iter_errors(doc)]


def objects(node, where="#"):
    """Every sub-schema with "properties", with where it is."""
    if isinstance(node, dict):
        if "properties" in node:
            yield where, node
        for k, v in node.items():
            yield from objects(v, f"{where}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from objects(v, f"{where}/{i}")


def test_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_every_object_is_closed_and_every_number_described():
    for where, obj in objects(SCHEMA):
        if obj.get("properties") and any(isinstance(v, dict) and v.get("description") for v in obj["properties"].values()):
            assert obj.get("additionalProperties") is False, f"{where} is not closed"

    def numbers(node, where="#"):
        if isinstance(node, dict):
            t = node.get("type")
            if t == "number" or (isinstance(t, list) and "number" in t):
                yield where, node
            for k, v in node.items():
                yield from numbers(v, f"{where}/{k}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                yield from numbers(v, f"{where}/{i}")

    for where, n in numbers(SCHEMA):
        assert n.get("description"), f"{where} does not say what it is"


def test_the_library_validates():
    assert errors(load(LIBRARY)) == []


def doc_examples():
    with open(DOC, encoding="utf-8") as f:
        text = f.read()
    blocks = [json.loads(b) for b in re.findall(r"```json\n(.*?)```", text, re.S)]
    return [b for b in blocks if isinstance(b, dict) and b.get("schema") == "atoll.ecosystem-definitions"]


def test_the_doc_has_a_whole_example():
    assert doc_examples()


@pytest.mark.parametrize("index", range(len(doc_examples())))
def test_doc_examples_validate(index):
    assert errors(doc_examples()[index]) == []


def library_with(edit):
    doc = copy.deepcopy(load(LIBRARY))
    edit(doc)
    return doc


REFUSED = {
    "unknown top-level key": lambda d: d.update(zz_not_a_key=1),
    "bad version": lambda d: d.update(version=2),
    "bad schema": lambda d: d.update(schema="atoll.scene"),
    "no version": lambda d: d.pop("version"),
    "bad material name": lambda d: d["materials"].update(Sand={}),
    "reserved name": lambda d: d["materials"].update(depth={}),
    "negative decay": lambda d: d["materials"]["sand"].update(decay=-0.1),
    "zero decay": lambda d: d["materials"]["sand"].update(decay=0),
    "unknown material key": lambda d: d["materials"]["sand"].update(density=1),
    "negative deposition": lambda d: d["types"]["reef"]["deposition"].update(sand=-1),
    "missing fitness": lambda d: d["types"]["reef"].pop("fitness"),
    "empty fitness": lambda d: d["types"]["reef"].update(fitness=""),
    "bad skeleton": lambda d: d["types"]["reef"].update(skeleton="line"),
    "target of another skeleton": lambda d: d["types"]["reef"].update(target_area=10),
    "missing target": lambda d: d["types"]["reef"].pop("target_length"),
    "zero target": lambda d: d["types"]["coral_colony"].update(target_radius=0),
    "threshold of 1": lambda d: d["types"]["reef"].update(survival_threshold=1),
    "bad shape": lambda d: d["types"]["reef"]["height_function"].update(shape="pyramid"),
    "none with a radius": lambda d: d["types"]["reef"].update(height_function={"shape": "none", "radius": 1}),
    "shape without category": lambda d: d["types"]["reef"]["height_function"].pop("category"),
    "depth outside A": lambda d: d["types"]["coral_colony"]["height_function"].update(depth=2),
    "height in A": lambda d: d["types"]["reef"]["height_function"].update(height=2),
    "bad effect": lambda d: d["types"]["reef"]["currents"].update(effect="push"),
    "scale without radius": lambda d: d["types"]["reef"]["currents"].pop("radius"),
    "colour out of range": lambda d: d["types"]["reef"].update(color=[0, 2, 0]),
    "colour of two values": lambda d: d["types"]["reef"].update(color=[0, 1]),
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_structural_refusals_are_refused_by_the_schema(name):
    assert errors(library_with(REFUSED[name])), f"the schema accepts a document with {name}"


def test_nulls_for_defaults_validate():
    def edit(d):
        d["materials"]["sand"]["mass"] = None
        d["types"]["reef"]["fitting"] = None
        d["types"]["reef"]["currents"] = None
        d["types"]["reef"]["height_function"]["depth"] = None
        d["types"]["coral_colony"]["height_function"]["height"] = None

    assert errors(library_with(edit)) == []


def reader_key_sets():
    with open(READER, encoding="utf-8") as f:
        source = f.read()
    sets = []
    for body in re.findall(r"allowKeys\([^{]*\{([^}]*)\}", source):
        sets.append(frozenset(re.findall(r'"([a-z_]+)"', body)))
    return sets


def test_object_keys_are_the_readers():
    reader = set(reader_key_sets())
    assert reader, "no allowKeys list found in the reader"
    schema_sets = {
        "top": SCHEMA,
        "material": DEFS["material"],
        "objectType": DEFS["objectType"],
        "heightFunction": DEFS["heightFunction"],
        "currents": DEFS["currents"],
    }
    for name, obj in schema_sets.items():
        assert frozenset(obj["properties"]) in reader, f"{name}: the schema's keys {sorted(obj['properties'])} are not a reader's"


def test_enums_are_the_readers():
    with open(READER, encoding="utf-8") as f:
        source = f.read()

    def names(array):
        body = re.search(array + r"\[\] = \{([^}]*)\}", source).group(1)
        return set(re.findall(r'"([A-Za-z_]+)"', body))

    assert set(DEFS["heightFunction"]["properties"]["shape"]["enum"]) == names("kShapeNames")
    assert set(DEFS["heightFunction"]["properties"]["category"]["enum"]) == names("kCategoryNames")
    assert set(DEFS["objectType"]["properties"]["skeleton"]["enum"]) == names("kSkeletonNames")
    assert set(DEFS["currents"]["properties"]["effect"]["enum"]) == names("kEffectNames")
