"""Scene documents through the Python API: every section read, checked and kept, the same
refusals as the CLI, and version 1 files migrated."""

import json
import os

import pytest

import atoll

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def two_sections():
    scene = atoll.default_scene()
    scene["island"]["grid"]["resolution"] = [48, 48]
    scene["erosion"] = {"preset": "rain", "terrain": {"initial": "island"}, "particles": 50, "iterations": 1}
    return scene


def test_every_section_is_checked_and_kept(tmp_path):
    scene = two_sections()
    lines = atoll.validate_scene(scene)
    assert len(lines) == 2 and lines[0].startswith("island (grid 48x48") and "preset 'rain'" in lines[1]
    atoll.save_scene(scene, tmp_path / "s.json")
    loaded = atoll.load_scene(tmp_path / "s.json")
    assert loaded["erosion"] == scene["erosion"] and loaded["version"] == atoll.SCENE_VERSION == 2
    assert atoll.SCENE_SECTIONS == ("island", "erosion", "ecosystem")


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s: s.update(eroison={}), "eroison: unknown section or key"),
        (lambda s: s.update(version=99), "version: scene version 99 is not supported"),
        (lambda s: s["erosion"].update(particels=3), "erosion: unknown key 'particels'"),
        (
            lambda s: s["erosion"]["emitter"].update(area=5)
            if "emitter" in s["erosion"]
            else s["erosion"].update(emitter={"kind": "rain", "area": 5}),
            "erosion.emitter.area",
        ),
    ],
)
def test_the_api_refuses_what_the_cli_refuses(change, message):
    scene = two_sections()
    change(scene)
    for call in (atoll.validate_scene, atoll.normalize_scene, atoll.erode):
        if call is atoll.normalize_scene and message.startswith("erosion"):
            continue  # normalizing reads the envelope and the island; the erosion section is kept as given
        with pytest.raises(atoll.SceneError, match=message.split(":")[0]):
            call(scene)


def test_a_version_1_file_is_migrated_and_keeps_its_results():
    path = os.path.join(ROOT, "tests", "data", "scenes", "v1_seed_and_erosion.json")
    old = json.load(open(path))
    migrated = atoll.normalize_scene(old)
    assert migrated["version"] == 2 and migrated["erosion"]["seed"] == 0  # the preset's seed, pinned
    as_v1 = atoll.erode(old)
    ignoring_the_document_seed = dict(old, version=2)
    del ignoring_the_document_seed["seed"]
    assert (as_v1.height == atoll.erode(ignoring_the_document_seed).height).all()
    assert not (as_v1.height == atoll.erode(dict(old, version=2)).height).all()  # version 2 uses seed 7
