"""The error hierarchy: one root, one root per layer, and the two kinds (input, internal).

Every exception class a layer defines is found by importing all of the layer's modules,
so a new error that forgets its root fails here without anyone listing it.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

from api.cli.classify import ObjectsError
from api.cli.infer import QueryError
from api.labeling import LabelingError
from api.service.errors import ApiError, ServiceError
from api.service.tokens import TokenFileError
from credal.errors import CredalError
from mapping.errors import MappingError
from ontology.errors import CredalMapError, InputError, InternalError, OntologyError
from perception.errors import PerceptionError
from perception.synthetic.photos import PhotoUnavailableError

LAYERS: dict[str, type[Exception]] = {
    "ontology": OntologyError,
    "credal": CredalError,
    "perception": PerceptionError,
    "mapping": MappingError,
    "api.service": ServiceError,
    "api.labeling": LabelingError,
}

#: Errors that are neither refused input nor a bug: the environment is not as needed.
ENVIRONMENT = (PhotoUnavailableError, TokenFileError)


def errors_defined_in(package: str) -> list[type[BaseException]]:
    """Every public exception class defined in ``package`` or one of its modules."""
    root = importlib.import_module(package)
    modules = [root]
    if hasattr(root, "__path__"):
        for info in pkgutil.walk_packages(root.__path__, package + "."):
            if not info.name.endswith("__main__"):
                modules.append(importlib.import_module(info.name))
    found = {
        cls for module in modules for _, cls in inspect.getmembers(module, inspect.isclass)
        if issubclass(cls, BaseException) and not issubclass(cls, Warning)
        and cls.__module__ == module.__name__
        and not cls.__name__.startswith("_")
    }
    return sorted(found, key=lambda cls: f"{cls.__module__}.{cls.__name__}")


@pytest.mark.parametrize("package", sorted(LAYERS))
def test_every_error_of_a_layer_derives_from_its_root_and_the_project_root(
        package: str) -> None:
    errors = errors_defined_in(package)
    assert LAYERS[package] in errors
    for error in errors:
        if error is CredalMapError or error in (InputError, InternalError):
            continue  # the root and the two kinds live in ontology.errors
        assert issubclass(error, LAYERS[package]), error
        assert issubclass(error, CredalMapError), error


@pytest.mark.parametrize("package", sorted(LAYERS))
def test_every_error_says_whose_fault_it_is(package: str) -> None:
    """Refused input (a 4xx), a bug, a service refusal with its own status, or the
    environment: an error the service could answer with the wrong status fails here."""
    roots = set(LAYERS.values()) - {OntologyError, LabelingError}
    for error in errors_defined_in(package):
        if error in roots or error in (CredalMapError, InputError, InternalError):
            continue
        kinds = [issubclass(error, InputError), issubclass(error, InternalError),
                 issubclass(error, ApiError), issubclass(error, ENVIRONMENT)]
        assert kinds.count(True) == 1, (error, kinds)


def test_the_command_line_errors_are_input_errors() -> None:
    for error in (ObjectsError, QueryError, LabelingError):
        assert issubclass(error, InputError)
        assert issubclass(error, CredalMapError)


def test_input_errors_are_value_errors_and_internal_errors_are_not() -> None:
    """Callers that catch ``ValueError`` for bad arguments keep working; a bug is never
    caught as bad input."""
    assert issubclass(InputError, ValueError)
    assert not issubclass(InternalError, ValueError)
    assert not issubclass(InternalError, InputError)
    assert issubclass(InternalError, RuntimeError)
