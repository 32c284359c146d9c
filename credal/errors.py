"""The root of the credal layer's errors (grounding, inference, readers and writers)."""

from __future__ import annotations

from ontology.errors import CredalMapError


class CredalError(CredalMapError):
    """Raised by the credal layer; each concrete error is also an ``InputError`` when the
    input was at fault (an ontology, objects, evidence, a network file)."""
