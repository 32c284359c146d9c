"""`credalmap detect --templates DIR IMAGE... [--json]`: find template objects in images.

Prints each image's detections (concept, inliers, confidence, outline), or one JSON
list with an ``error`` for an image that cannot be read; a texture-poor template is
warned about on stderr. Exit status: 0 when every image
was read, 1 when some could not be (the others are still reported), 2 when the ontology
or the template library is unusable. Options and output: docs/command-line.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from perception.limits import DEFAULT_MAX_PIXELS

if TYPE_CHECKING:
    from perception.detector import Detection


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "detect",
        help="detect template objects in images (SIFT + RANSAC)",
        description="Detect and count the template library's objects in each image.",
    )
    parser.add_argument("images", nargs="+", type=Path, metavar="IMAGE")
    parser.add_argument(
        "--templates",
        required=True,
        type=Path,
        metavar="DIR",
        help="template library: one sub-folder of images per concept",
    )
    parser.add_argument(
        "--ontology",
        type=Path,
        metavar="FILE",
        help="ontology whose concepts may name template folders (default: bundled indoor)",
    )
    parser.add_argument(
        "--cache",
        type=Path,
        metavar="DIR",
        help="template feature cache (default: DIR/.sift-cache)",
    )
    parser.add_argument(
        "--max-pixels",
        type=int,
        default=DEFAULT_MAX_PIXELS,
        metavar="N",
        help=f"refuse images with more pixels than this (default {DEFAULT_MAX_PIXELS})",
    )
    parser.add_argument(
        "--accurate",
        action="store_true",
        help="find keypoints on the doubled image as plain SIFT does: more small objects "
        "found, about three times slower (default: the fast setting)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ontology.errors import OntologyError
    from ontology.formats import UnknownFormatError
    from perception.detector import ACCURATE, Detector, DetectorParams
    from perception.errors import ImageError, PerceptionInputError
    from perception.library import TemplateLibrary

    try:
        concepts = _known_concepts(args.ontology)
        library = TemplateLibrary.load(
            args.templates, concepts, cache_dir=args.cache, max_pixels=args.max_pixels
        )
    except (OntologyError, UnknownFormatError, PerceptionInputError) as error:
        print(f"credalmap detect: {error}", file=sys.stderr)
        return 2
    for warning in library.warnings:
        print(f"credalmap detect: warning: {warning}", file=sys.stderr)
    params = ACCURATE if args.accurate else DetectorParams()
    detector = Detector(library, replace(params, max_pixels=args.max_pixels))
    report: list[dict] = []
    failed = False
    for path in args.images:
        try:
            detections = detector.detect_file(path)
        except ImageError as error:
            failed = True
            report.append({"image": str(path), "error": str(error)})
            if not args.json:
                print(f"credalmap detect: {error}", file=sys.stderr)
            continue
        report.append({"image": str(path), "detections": [d.to_json() for d in detections]})
        if not args.json:
            print(_describe(path, detections))
    if args.json:
        json.dump(report, sys.stdout, indent=2)
        print()
    return 1 if failed else 0


def _known_concepts(path: Path | None) -> tuple[str, ...]:
    """The concept names of ``path``'s ontology, or of the bundled one."""
    from ontology import default_ontology
    from ontology.errors import Diagnostic, OntologyFormatError
    from ontology.formats import read_ontology

    if path is None:
        return default_ontology().concepts
    if not path.is_file():
        problem = "is a directory" if path.is_dir() else "no such file"
        raise OntologyFormatError([Diagnostic(None, f"{path}: {problem}")])
    return read_ontology(path).concepts


def _describe(path: Path, detections: list[Detection]) -> str:
    lines = [f"{path}: {len(detections)} detection{'s' * (len(detections) != 1)}"]
    for d in detections:
        box = " ".join(f"({x:.0f},{y:.0f})" for x, y in d.corners)
        lines.append(f"  {d.concept}  inliers={d.inliers}  confidence={d.confidence:.2f}  {box}")
    return "\n".join(lines)
