"""The service's template libraries: texture-poor templates are logged, named inside the
library (never by the temporary folder an upload sits in)."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from api.service.services import Services
from api.service.settings import Settings
from perception.library import MIN_KEYPOINTS
from perception.synthetic.scenes import make_template_set


@pytest.fixture
def services(tmp_path):
    opened = Services.open(Settings(data_dir=tmp_path / "data", load_sample=False,
                                    token="a-test-token-of-enough-length"))
    yield opened
    opened.close()


def _plain() -> bytes:
    ok, encoded = cv2.imencode(".png", np.full((160, 160), 128, np.uint8))
    assert ok
    return encoded.tobytes()


def test_the_data_dir_library_logs_its_texture_poor_templates(services, caplog) -> None:
    folder = make_template_set(["Chair"], seed=4).write(services.settings.templates_dir)
    (folder / "Monitor").mkdir()
    (folder / "Monitor" / "plain.png").write_bytes(_plain())
    with caplog.at_level(logging.WARNING, logger="credalmap.templates"):
        library = services.vision.service_library()
    assert {t.concept for t in library.templates} == {"Chair", "Monitor"}
    (record,) = [r for r in caplog.records if r.name == "credalmap.templates"]
    assert record.getMessage() == (
        f"template library templates/: Monitor/plain.png: only 0 SIFT keypoints, fewer "
        f"than the minimum of {MIN_KEYPOINTS} for reliable detection: this texture-poor "
        "template will be found less often, mostly when large in the frame and not partly "
        "hidden (a larger, sharper or more textured view of the object helps)")


def test_an_uploaded_texture_poor_template_is_logged_by_its_place_in_the_upload(
    services, caplog
) -> None:
    chair = make_template_set(["Chair"], seed=4).templates[0].image
    ok, encoded = cv2.imencode(".png", chair)
    assert ok
    with caplog.at_level(logging.WARNING, logger="credalmap.templates"):
        services.vision.uploaded_library([("Chair", encoded.tobytes()), ("Monitor", _plain())])
    (record,) = [r for r in caplog.records if r.name == "credalmap.templates"]
    message = record.getMessage()
    assert message.startswith("uploaded templates: Monitor/2.png: only 0 SIFT keypoints")
    assert "credalmap-templates-" not in message
