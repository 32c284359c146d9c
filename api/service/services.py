"""Everything one running service holds, opened together from the settings.

Routers reach it with the ``get_services`` dependency (``api.web.deps``), so tests and
the CLI build the same object and no module keeps global state.
"""

from __future__ import annotations

import gc
import sys
from dataclasses import dataclass, field

from api.service.acknowledged import Acknowledgements
from api.service.cache import AnswerCache
from api.service.classifier import Classifier
from api.service.damage import check_store
from api.service.knowledge import KnowledgeBase
from api.service.live_maps import MapRegistry
from api.service.settings import Settings
from api.service.store import Store
from api.service.tokens import load_or_create_write_token
from api.service.vision import Vision


@dataclass
class Services:
    settings: Settings
    store: Store
    knowledge: KnowledgeBase
    classifier: Classifier
    maps: MapRegistry
    vision: Vision
    write_token: str
    acknowledgements: Acknowledgements
    #: Answers of read requests, kept until the map or the ontology changes.
    cache: AnswerCache = field(default_factory=AnswerCache)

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
        acknowledgements = Acknowledgements(settings.acknowledgements_dir)
        check_store(store, acknowledgements)  # before anything is written or replayed
        knowledge = KnowledgeBase(store, settings.ontology_path, settings.limits)
        classifier = Classifier(knowledge, settings.limits)
        maps = MapRegistry(store, knowledge, classifier, settings, acknowledgements)
        vision = Vision(settings.templates_dir, knowledge, settings.limits.max_image_bytes,
                        settings.limits.max_pixels)
        return cls(settings, store, knowledge, classifier, maps, vision, token,
                   acknowledgements)

    def close(self) -> None:
        self.acknowledgements.close()
        self.store.close()
        gc.unfreeze()  # what the maps froze (``live_maps.settle_heap``) is collectable again
