"""Service settings: embedded defaults, overridden by environment variables and CLI flags.

``make run`` starts the service with no arguments at all, so every setting has a default
that works on a fresh machine: the bundled ontology, a store under ``./var/credalmap``
(or ``$CREDALMAP_DATA``) and the bundled sample tour as map ``sample``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from api.service.limits import Limits

DEFAULT_DATA_DIR = Path("var/credalmap")


def _env_path(name: str) -> Path | None:
    value = os.environ.get(name)
    return Path(value) if value else None


@dataclass(frozen=True)
class Settings:
    """Everything the service reads at start-up; one instance per app."""

    data_dir: Path = field(default_factory=lambda: _env_path("CREDALMAP_DATA") or DEFAULT_DATA_DIR)
    token_file: Path | None = field(default_factory=lambda: _env_path("CREDALMAP_TOKEN_FILE"))
    token: str | None = field(default_factory=lambda: os.environ.get("CREDALMAP_TOKEN") or None)
    #: What one request may cost (``api.service.limits``).
    limits: Limits = field(default_factory=Limits)
    #: How often (seconds) the ontology file in the data dir is checked for edits.
    watch_interval: float = 1.0
    #: The map a query without ``map M`` reads.
    default_map: str = "sample"
    #: Load the bundled sample tour as map ``default_map`` when the store has no such map.
    load_sample: bool = True
    #: Record a replay checkpoint (digest of the map state) and a snapshot every this many
    #: observations, or a twentieth of the map's (``api.service.live_maps.snapshot_due``).
    checkpoint_every: int = 25

    @property
    def database_path(self) -> Path:
        return self.data_dir / "credalmap.sqlite3"

    @property
    def ontology_path(self) -> Path:
        """The person-editable copy of the current ontology, watched for edits."""
        return self.data_dir / "ontology.cralc"

    @property
    def acknowledgements_dir(self) -> Path:
        """Per map, what was answered with success (``api.service.acknowledged``)."""
        return self.data_dir / "acknowledged"

    @property
    def templates_dir(self) -> Path:
        """The service's template library: one sub-folder of images per object concept."""
        return self.data_dir / "templates"

    @property
    def write_token_path(self) -> Path:
        return self.token_file or self.data_dir / "write-token"
