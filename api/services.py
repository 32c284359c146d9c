"""Everything one running service holds, opened together from the settings.

Routers reach it with the ``get_services`` dependency, so tests and the CLI build the
same object and no module keeps global state.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass

from fastapi import Request

from api.auth import load_or_create_write_token
from api.sample import load_sample_tour
from api.service.classifier import Classifier
from api.service.knowledge import KnowledgeBase
from api.service.live_maps import MapRegistry
from api.service.settings import Settings
from api.service.store import Store
from api.service.vision import Vision

log = logging.getLogger("credalmap.api")


@dataclass
class Services:
    settings: Settings
    store: Store
    knowledge: KnowledgeBase
    classifier: Classifier
    maps: MapRegistry
    vision: Vision
    write_token: str

    @classmethod
    def open(cls, settings: Settings) -> Services:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        token, created = load_or_create_write_token(settings)
        if created:
            # Printed once: on later starts the token is read back from the file.
            print(
                f"credalmap: generated a write token (saved to {settings.write_token_path}, "
                f"mode 0600):\n{token}",
                file=sys.stderr, flush=True,
            )
        store = Store(settings.database_path)
        knowledge = KnowledgeBase(store, settings.ontology_path)
        classifier = Classifier(knowledge)
        maps = MapRegistry(store, knowledge, classifier, settings)
        if settings.load_sample and store.get_map(settings.default_map) is None:
            load_sample_tour(maps, settings.default_map)
            log.info("loaded the bundled sample tour as map %r", settings.default_map)
        vision = Vision(settings.templates_dir, knowledge, settings.max_image_bytes,
                        settings.max_pixels)
        return cls(settings, store, knowledge, classifier, maps, vision, token)

    def close(self) -> None:
        self.store.close()


def get_services(request: Request) -> Services:
    """FastAPI dependency: the services of the app serving this request."""
    return request.app.state.services
