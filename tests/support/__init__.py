"""What the tests share: a real server, random networks and ontologies, small ontologies
and maps, and the repository's root (tests run from any folder)."""

from pathlib import Path

#: The repository's root folder (where README.md and pyproject.toml are).
ROOT = Path(__file__).resolve().parents[2]
