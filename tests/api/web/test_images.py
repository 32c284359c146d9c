"""Images over HTTP: classification and map observations from camera frames, with an
uploaded template library or the one in the data dir. The oracle is the same pipeline
(perception + credal) called in the test process, and the scene's own ground truth."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import pytest

import ontology
from credal.classify import classify
from perception.detector import Detector
from perception.images import decode_gray
from perception.library import TemplateLibrary
from perception.likelihoods import to_evidence
from perception.synthetic.scenes import SceneParams, make_scene, make_template_set
from tests.support.api_server import Server

EASY = SceneParams(instances=(3, 3), distractors=(0, 1), scale=(0.6, 1.0),
                   rotation=(-20.0, 20.0), perspective=0.05, blur=(0.0, 0.3), noise=(0.0, 1.0),
                   occlusion_probability=0.0)


@pytest.fixture(scope="module")
def scene_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, bytes, dict[str, int]]:
    folder = tmp_path_factory.mktemp("templates")
    templates = make_template_set(["Chair", "Monitor"], seed=4)
    templates.write(folder)
    scene = make_scene(templates, seed=15, params=EASY)
    assert set(scene.counts()) == {"Chair", "Monitor"}
    ok, encoded = cv2.imencode(".png", scene.image)
    assert ok
    return folder, encoded.tobytes(), dict(scene.counts())


def expected_intervals(folder: Path, image: bytes) -> dict[str, tuple[float, float]]:
    library = TemplateLibrary.load(folder, ontology.default_ontology().concepts,
                                   cache_dir=folder.parent / "oracle-cache")
    evidence = to_evidence(Detector(library).detect(decode_gray(image, "frame")))
    return classify(ontology.default_ontology(), evidence).intervals


def template_parts(folder: Path) -> tuple[list, list[tuple[str, str]]]:
    files = [("templates", (p.name, p.read_bytes(), "image/png"))
             for p in sorted(folder.glob("*/*.png"))]
    concepts = [("template_concepts", p.parent.name) for p in sorted(folder.glob("*/*.png"))]
    return files, concepts


def test_classify_an_image_with_uploaded_templates(server: Server, scene_files) -> None:
    folder, image, truth = scene_files
    files, concepts = template_parts(folder)
    response = server.client.post(
        "/classify/image", data={"template_concepts": [c for _, c in concepts]},
        files=[("image", ("frame.png", image, "image/png")), *files])
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["objects"] == truth
    expected = expected_intervals(folder, image)
    for concept, (lo, hi) in expected.items():
        assert body["intervals"][concept]["lower"] == pytest.approx(lo, abs=1e-12)
        assert body["intervals"][concept]["upper"] == pytest.approx(hi, abs=1e-12)


def test_bad_images_and_templates_are_400(server: Server, scene_files) -> None:
    folder, image, _ = scene_files
    files, concepts = template_parts(folder)
    frame = ("image", ("frame.png", image, "image/png"))
    cases = [
        # not an image
        dict(data={"template_concepts": [c for _, c in concepts]},
             files=[("image", ("x.png", b"not an image", "image/png")), *files]),
        # a template for a concept the ontology does not have
        dict(data={"template_concepts": ["Chiar"] * len(files)}, files=[frame, *files]),
        # concepts and templates do not pair up
        dict(data={"template_concepts": ["Chair"]}, files=[frame, *files]),
        # no uploaded templates and no library in the data dir
        dict(files=[frame]),
    ]
    for case in cases:
        response = server.client.post("/classify/image", **case)
        assert response.status_code == 400, response.text
        assert "/tmp" not in response.json()["error"]  # no server paths leak


def test_image_observation_with_the_data_dir_library(server: Server, scene_files) -> None:
    folder, image, truth = scene_files
    shutil.copytree(folder, server.data_dir / "templates", dirs_exist_ok=True)
    assert server.client.post("/maps", json={"id": "camera"}, headers=server.auth()
                              ).status_code == 201
    response = server.client.post(
        "/maps/camera/observations/image", headers=server.auth(),
        data={"x": "0.5", "y": "0", "theta": "0"},
        files=[("image", ("frame.png", image, "image/png"))])
    assert response.status_code == 201, response.text
    region = server.client.get("/maps/camera/regions").json()[0]
    assert region["objects"] == truth
    refused = server.client.post(
        "/maps/camera/observations/image", headers=server.auth(),
        data={"x": "nan", "y": "0", "theta": "0"},
        files=[("image", ("frame.png", image, "image/png"))])
    assert refused.status_code == 422
    assert server.client.get("/maps/camera").json()["observations"] == 1
