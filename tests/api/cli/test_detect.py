"""`credalmap detect`: text and JSON reports, per-image errors, exit statuses."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from api.cli import main
from perception.detector import ACCURATE, DetectorParams
from perception.geometry import image_corners
from perception.library import MIN_KEYPOINTS
from perception.synthetic.photos import photo
from perception.synthetic.scenes import make_template_set


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> tuple[Path, Path, Path]:
    """A template library (Chair, Monitor), a frame with two chairs and a plain frame."""
    root = tmp_path_factory.mktemp("cli")
    templates = make_template_set(["Chair", "Monitor"], seed=4)
    folder = templates.write(root / "templates")
    chair = next(t for t in templates.templates if t.concept == "Chair").image
    frame = cv2.resize(photo("balbianello-3"), (960, 720), interpolation=cv2.INTER_CUBIC)
    height, width = chair.shape
    for offset in ([40, 60], [560, 300]):
        corners = image_corners(width, height) * 1.2 + offset
        homography = cv2.getPerspectiveTransform(
            image_corners(width, height).astype(np.float32), corners.astype(np.float32)
        )
        warped = cv2.warpPerspective(chair, homography, (960, 720))
        mask = cv2.warpPerspective(np.full_like(chair, 255), homography, (960, 720)) > 127
        frame[mask] = warped[mask]
    two_chairs = root / "two-chairs.png"
    cv2.imwrite(str(two_chairs), frame)
    plain = root / "plain.png"
    cv2.imwrite(str(plain), photo("moon"))
    return folder, two_chairs, plain


@pytest.mark.parametrize(
    ("option", "params"), [([], DetectorParams()), (["--accurate"], ACCURATE)]
)
def test_json_report_lists_detections_per_image(
    workspace, capsys, option: list[str], params: DetectorParams
) -> None:
    folder, two_chairs, plain = workspace
    arguments = ["detect", "--templates", str(folder), str(two_chairs), str(plain), "--json"]
    status = main(arguments + option)
    assert status == 0
    report = json.loads(capsys.readouterr().out)
    assert [entry["image"] for entry in report] == [str(two_chairs), str(plain)]
    chairs = report[0]["detections"]
    assert [d["concept"] for d in chairs] == ["Chair", "Chair"]
    for d in chairs:
        assert set(d) == {"concept", "box", "inliers", "confidence"}
        assert len(d["box"]) == 4 and all(len(p) == 2 for p in d["box"])
        assert d["inliers"] >= params.min_inliers and 0 < d["confidence"] <= 1
    assert report[1]["detections"] == []


def test_text_report(workspace, capsys) -> None:
    folder, two_chairs, _ = workspace
    assert main(["detect", "--templates", str(folder), str(two_chairs)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{two_chairs}: 2 detections")
    assert out.count("  Chair  inliers=") == 2


def test_a_bad_image_is_reported_and_the_others_still_run(workspace, tmp_path, capsys) -> None:
    folder, two_chairs, _ = workspace
    empty = tmp_path / "empty.jpg"
    empty.write_bytes(b"")
    status = main(["detect", "--templates", str(folder), str(empty), str(two_chairs), "--json"])
    assert status == 1
    report = json.loads(capsys.readouterr().out)
    assert report[0] == {"image": str(empty), "error": f"{empty}: empty file (0 bytes)"}
    assert len(report[1]["detections"]) == 2

    assert main(["detect", "--templates", str(folder), str(tmp_path / "missing.png")]) == 1
    assert "missing.png: no such file" in capsys.readouterr().err


def test_unknown_concept_folder_fails_before_any_image(workspace, tmp_path, capsys) -> None:
    folder, two_chairs, _ = workspace
    odd = tmp_path / "odd"
    (odd / "Widget").mkdir(parents=True)
    cv2.imwrite(str(odd / "Widget" / "w.png"), photo("camera")[100:300, 100:300])
    assert main(["detect", "--templates", str(odd), str(two_chairs)]) == 2
    err = capsys.readouterr().err
    assert "unknown concept 'Widget'" in err and "Chair" in err and "Traceback" not in err

    ontology = tmp_path / "widgets.cralc"
    ontology.write_text("concept Widget\nP(Widget) in [0.1, 0.5]\n")
    status = main(["detect", "--templates", str(odd), "--ontology", str(ontology), str(two_chairs)])
    assert status == 0
    assert (
        main(
            [
                "detect",
                "--templates",
                str(odd),
                "--ontology",
                str(tmp_path / "no.cralc"),
                str(two_chairs),
            ]
        )
        == 2
    )
    assert "no.cralc: no such file" in capsys.readouterr().err


def test_a_texture_poor_template_is_warned_about_and_the_library_still_works(
    workspace, tmp_path, capsys
) -> None:
    folder, two_chairs, _ = workspace
    library = tmp_path / "templates"
    shutil.copytree(folder, library, ignore=shutil.ignore_patterns(".sift-cache"))
    plain = library / "Monitor" / "plain.png"
    cv2.imwrite(str(plain), np.full((160, 160), 128, np.uint8))
    status = main(["detect", "--templates", str(library), str(two_chairs), "--json"])
    assert status == 0
    captured = capsys.readouterr()
    assert (f"credalmap detect: warning: {plain}: only 0 SIFT keypoints, fewer than the "
            f"minimum of {MIN_KEYPOINTS}") in captured.err
    assert captured.err.count("warning:") == 1  # the textured templates are not named
    assert [d["concept"] for d in json.loads(captured.out)[0]["detections"]] == ["Chair"] * 2
