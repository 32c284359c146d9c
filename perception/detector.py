"""Template detection: which library objects appear in a frame, where, and how many.

SIFT on the frame, frame-to-library matching with a ratio test against the nearest
rival, Hough voting for each template's pose (``perception.hough``), a RANSAC homography
per pose cluster with a minimum of inliers and a plausible outline
(``perception.geometry``), one count per object. A texture-poor template, which rarely
reaches the inliers, also has the poses of a few agreeing matches confirmed by its
pixels (``perception.confirmation``); one still not found is searched for by
correlation (``perception.plain_search``), confirmed the same way. The steps, the
settings and the confidence: docs/design.md §4.2-4.3.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from perception.confirmation import THUMBNAIL_SIDE, ConfirmParams, FramePyramid, confirm
from perception.errors import TemplateLibraryError
from perception.features import SiftParams, compute_features
from perception.geometry import (
    ShapeBounds,
    implausibility,
    points_in_convex_quad,
    project,
    quad_iou,
    signed_area,
)
from perception.hough import HoughParams, MatchedKeypoints, pose_clusters
from perception.images import read_gray
from perception.library import Template, TemplateLibrary
from perception.limits import DEFAULT_MAX_PIXELS
from perception.matching import (
    DescriptorIndex,
    MatchParams,
    RansacParams,
    fit_homography,
    iterations_to_find,
)
from perception.plain_search import PlainTemplate, SearchParams, explained_by

FAST_FRAME_SIFT = SiftParams(
    max_side=1600, contrast_threshold=0.01, sigma=1.2, detection_scale=0.5, root=True
)
"""Frame features of the default detector: keypoints on the half-size frame, SIFT's base
blur 1.2, so the finest keypoints are 1.5 frame pixels; the templates' contrast
threshold (0.01), so that the faint corners of a small instance meet those of the
template's small scales; RootSIFT descriptors like the templates' (docs/design.md
§4.2)."""

@dataclass(frozen=True)
class DetectorParams:
    """Everything that tunes detection; the defaults, and why, in docs/design.md §4.2.

    * ``sift``: frame features (``FAST_FRAME_SIFT``, or ``ACCURATE``'s);
    * ``matching``: the ratio test (0.95) and the FLANN leaves visited (16);
    * ``neighbours``/``twin_radius``: how many nearest library descriptors the ratio
      test looks at, and how close (template pixels) two keypoints of one template may
      be to count as one point seen at two pyramid levels;
    * ``min_inliers``; ``half_count``: of the confidence (docs/design.md §4.3);
    * ``similarity_tolerance``/``similarity_iterations``: the cheap screen of a cluster,
      a similarity RANSAC whose tolerance is this fraction of the predicted size;
    * ``duplicate_iou``: overlap above which two detections of a concept are one object;
    * ``max_pixels``: largest frame accepted by ``detect_file``;
    * ``confirmation``, ``confirm_votes``, ``confirm_tolerance``, ``confirm_per_template``,
      ``confirm_budget``: the pixel confirmation of texture-poor templates' poses
      (``perception.confirmation``): poses of at least this many matches agreeing on a
      similarity within this fraction of the predicted size, at most so many per
      template and so many per frame (the strongest first); ``confirm_min_side``: the
      smallest instance (frame pixels along the template's longer side) confirmed;
      ``confirm_singles``: poses of single matches proposed per texture-poor template,
      confirmed only at the higher ``confirm_single_correlation`` (one match agrees with
      nothing: chance poses align to 0.93-0.94 on generated empty scenes);
    * ``search``: the correlation search for texture-poor templates that neither
      keypoints nor confirmation found, and how its aligned poses are accepted
      (``perception.plain_search``).
    """

    sift: SiftParams = FAST_FRAME_SIFT
    matching: MatchParams = field(default_factory=lambda: MatchParams(ratio=0.95, checks=16))
    ransac: RansacParams = field(default_factory=RansacParams)
    shape: ShapeBounds = field(default_factory=ShapeBounds)
    hough: HoughParams = field(default_factory=HoughParams)
    neighbours: int = 4
    twin_radius: float = 3.0
    min_inliers: int = 7
    half_count: float = 15.0
    max_instances: int = 20
    similarity_tolerance: float = 0.15
    similarity_iterations: int = 300
    duplicate_iou: float = 0.5
    max_pixels: int = DEFAULT_MAX_PIXELS
    confirmation: ConfirmParams = field(default_factory=ConfirmParams)
    confirm_votes: int = 2
    confirm_tolerance: float = 0.04
    confirm_per_template: int = 3
    confirm_budget: int = 8
    confirm_singles: int = 1
    confirm_single_correlation: float = 0.95
    confirm_min_side: float = 1.5 * THUMBNAIL_SIDE
    search: SearchParams = field(default_factory=SearchParams)


ACCURATE = DetectorParams(
    sift=SiftParams(max_side=1600, contrast_threshold=0.015, detection_scale=1.0, root=True),
    min_inliers=8,
)
"""Accuracy over speed: keypoints found on the doubled frame, as plain SIFT does, then
described on the frame's own grid like the templates; chance fits have more inliers
there, hence the higher minimum (docs/design.md §4.2)."""


@dataclass(frozen=True, eq=False)
class Detection:
    """One object instance: its concept, the template that found it, the template's
    outline projected into the frame, and the evidence behind it. ``correlation`` is
    set when the template's pixels confirmed the pose (then ``inliers`` counts the few
    matches that proposed it)."""

    concept: str
    template: Path
    corners: np.ndarray
    inliers: int
    inlier_ratio: float
    confidence: float
    correlation: float | None = None

    def to_json(self) -> dict:
        found = {
            "concept": self.concept,
            "box": [[round(float(x), 2), round(float(y), 2)] for x, y in self.corners],
            "inliers": self.inliers,
            "confidence": round(self.confidence, 4),
        }
        if self.correlation is not None:
            found["correlation"] = round(self.correlation, 4)
        return found


@dataclass(frozen=True, eq=False)
class _Pose:
    """A texture-poor template's pose proposed by agreeing matches (their template and
    frame points, (N, 2) each), awaiting pixel confirmation; ``matched`` holds the frame
    points of all the template's matches."""

    template: Template
    homography: np.ndarray
    seeds: tuple[np.ndarray, np.ndarray]
    matched: np.ndarray

    @property
    def votes(self) -> int:
        return len(self.seeds[0])


class Detector:
    """Detects a library's templates in frames; build once, use for many frames."""

    def __init__(self, library: TemplateLibrary, params: DetectorParams | None = None) -> None:
        self.library = library
        self.params = params or DetectorParams()
        if library.params.root != self.params.sift.root:
            kinds = {True: "RootSIFT", False: "plain SIFT"}
            raise TemplateLibraryError(
                library.folder,
                f"the templates have {kinds[library.params.root]} descriptors, the frames "
                f"{kinds[self.params.sift.root]}: they cannot be matched (load the library "
                "and build the detector with the same `root`)",
            )
        templates = library.templates
        sizes = [len(t.features) for t in templates]
        concept_numbers = {c: n for n, c in enumerate(library.concepts)}
        self._template_of = np.repeat(np.arange(len(templates)), sizes)
        self._concept_of = np.repeat([concept_numbers[t.concept] for t in templates], sizes)
        self._points = np.concatenate([t.features.points for t in templates])
        self._sizes = np.concatenate([t.features.sizes for t in templates])
        self._angles = np.concatenate([t.features.angles for t in templates])
        self._index = DescriptorIndex(
            np.concatenate([t.features.descriptors for t in templates]), self.params.matching
        )
        self._plain = {
            t.path: PlainTemplate(t.thumbnail, t.size,
                                  self.params.search)
            for t in templates if t.texture_poor
        }

    @property
    def descriptor_count(self) -> int:
        """Template descriptors in the index (the size of the search each frame pays)."""
        return self._index.size

    def detect_file(self, path: str | Path) -> list[Detection]:
        """Detections in an image file (bad files raise a specific ``ImageError``)."""
        return self.detect(read_gray(path, self.params.max_pixels))

    def detect(self, gray: np.ndarray) -> list[Detection]:
        """Detections in a 2-D uint8 frame, strongest first within each concept."""
        frame = compute_features(gray, self.params.sift)
        frame_idx, library_idx, ratios = self._distinctive_matches(frame.descriptors)
        owners = self._template_of[library_idx]
        found: list[Detection] = []
        poses: list[_Pose] = []
        for number, template in enumerate(self.library.templates):
            mine = owners == number
            f, t = frame_idx[mine], library_idx[mine]
            matches = MatchedKeypoints(
                frame.points[f],
                frame.sizes[f],
                frame.angles[f],
                self._points[t],
                self._sizes[t],
                self._angles[t],
            )
            instances = self._instances(template, matches)
            found += instances
            if template.texture_poor:
                poses += self._proposed_poses(template, matches, ratios[mine], instances)
        if poses or self._plain:
            pyramid = FramePyramid(gray)
            found += self._confirmed(pyramid, poses, found)
            found += self._searched(pyramid, found)
        return self._without_duplicates(found)

    def _distinctive_matches(
        self, descriptors: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(frame index, library index, distance ratio) of the matches passing the ratio
        test against the nearest *rival*: a library descriptor of another concept, or of
        the same template but elsewhere in it. Descriptors of the same concept's other templates
        (maybe other views of the same object) and of the same template point at another
        pyramid level are no rivals, as Lowe (2004, section 7.1) compares against the
        closest neighbour "known to come from a different object". When none of the
        ``neighbours - 1`` runners-up is a rival, the farthest one stands in: it is
        nearer than any rival, so the test only gets stricter."""
        k = min(self.params.neighbours, self._index.size)
        if k < 2 or len(descriptors) == 0:
            return np.empty(0, np.intp), np.empty(0, np.intp), np.empty(0)
        neighbours, distances = self._index.nearest(descriptors, k)
        best, others = neighbours[:, :1], neighbours[:, 1:]
        apart = np.linalg.norm(self._points[others] - self._points[best], axis=2)
        rival = (self._concept_of[others] != self._concept_of[best]) | (
            (self._template_of[others] == self._template_of[best])
            & (apart > self.params.twin_radius)
        )
        runner_up = np.where(rival.any(axis=1), rival.argmax(axis=1), k - 2) + 1
        second = distances[np.arange(len(distances)), runner_up]
        ratio = distances[:, 0] / np.maximum(second, 1e-12)
        keep = ratio < self.params.matching.ratio
        return np.flatnonzero(keep), neighbours[keep, 0], ratio[keep]

    def _instances(self, template: Template, matches: MatchedKeypoints) -> list[Detection]:
        """Every instance of one template: verify each Hough pose cluster with RANSAC,
        widen the consensus to all matches the homography explains, and retire the
        matches inside an accepted outline so that the next instance is found afresh."""
        params = self.params
        size = template.size
        clusters = pose_clusters(matches, size, params.min_inliers, params.hough)
        active = np.ones(len(matches), dtype=bool)
        detections: list[Detection] = []
        for cluster in clusters:
            members = cluster[active[cluster]]
            if len(members) < params.min_inliers:
                continue
            found = self._verify(template, matches, members, active)
            if found is None:
                continue
            detection, retired = found
            detections.append(detection)
            active &= ~retired
            if len(detections) >= params.max_instances:
                break
        return detections

    def _verify(
        self,
        template: Template,
        matches: MatchedKeypoints,
        members: np.ndarray,
        active: np.ndarray,
    ) -> tuple[Detection, np.ndarray] | None:
        """RANSAC on a cluster; on success, the detection and the matches it retires."""
        params = self.params
        source, target = matches.template_points, matches.frame_points
        # Screen with a 2-point similarity RANSAC (cheap: few samples reach an
        # all-inlier pair), loose enough for the cluster's perspective; clutter clusters
        # end here, before the costlier 4-point homography RANSAC.
        size = max(template.size)
        scale = _median(matches.frame_sizes[members] / matches.template_sizes[members])
        loose = max(params.ransac.threshold, params.similarity_tolerance * scale * size)
        iterations = iterations_to_find(
            len(members), params.min_inliers, 2, params.ransac.confidence
        )
        screen = _similarity(
            source[members],
            target[members],
            loose,
            min(params.similarity_iterations, iterations),
            params.ransac.confidence,
        )
        if screen is None or screen[1].sum() < params.min_inliers:
            return None
        members = members[screen[1]]
        fit = fit_homography(source[members], target[members], params.ransac, params.min_inliers)
        if fit is None or fit[1].sum() < params.min_inliers:
            return None
        # All active matches the cluster's homography explains, then a refit on them.
        projected, _ = project(fit[0], source)
        error = np.linalg.norm(projected - target, axis=1)
        support = np.flatnonzero(active & (error < params.ransac.threshold))
        fit = fit_homography(source[support], target[support], params.ransac, params.min_inliers)
        if fit is None:
            return None
        homography, inlier_mask = fit
        inliers = support[inlier_mask]
        if len(inliers) < params.min_inliers:
            return None
        if implausibility(homography, template.corners, params.shape) is not None:
            return None
        outline, _ = project(homography, template.corners)
        inside = active & points_in_convex_quad(target, outline, margin=params.ransac.threshold)
        inside[inliers] = True
        ratio = len(inliers) / int(inside.sum())
        detection = Detection(
            concept=template.concept,
            template=template.path,
            corners=outline,
            inliers=len(inliers),
            inlier_ratio=ratio,
            confidence=ratio * len(inliers) / (len(inliers) + params.half_count),
        )
        return detection, inside

    def _proposed_poses(
        self,
        template: Template,
        matches: MatchedKeypoints,
        ratios: np.ndarray,
        instances: list[Detection],
    ) -> list[_Pose]:
        """Poses of a texture-poor template away from the instances already found:
        first those a few matches agree on (Hough bins of ``confirm_votes`` or more, a
        similarity within ``confirm_tolerance``), strongest first, then the poses of
        single matches (a keypoint's position, scale and orientation are a similarity),
        the ``confirm_singles`` most distinctive (lowest distance ratio) first: a plain
        template's best match is most often right although no second one agrees."""
        params = self.params
        size = template.size
        outlines = [d.corners for d in instances]
        poses: list[_Pose] = []
        for cluster in pose_clusters(matches, size, params.confirm_votes, params.hough):
            if len(poses) >= params.confirm_per_template:
                break
            scale = _median(matches.frame_sizes[cluster] / matches.template_sizes[cluster])
            fit = _similarity(
                matches.template_points[cluster],
                matches.frame_points[cluster],
                max(params.ransac.threshold, params.confirm_tolerance * scale * max(size)),
                params.similarity_iterations,
                params.ransac.confidence,
            )
            if fit is None or fit[1].sum() < params.confirm_votes:
                continue
            pose = self._new_pose(template, np.vstack([fit[0], [0.0, 0.0, 1.0]]),
                                  matches, cluster[fit[1]], outlines)
            if pose is not None:
                poses.append(pose)
        singles = 0
        for match in np.argsort(ratios, kind="stable"):
            if singles >= params.confirm_singles:
                break
            pose = self._new_pose(template, _keypoint_similarity(matches, int(match)),
                                  matches, np.array([match]), outlines)
            if pose is not None:
                poses.append(pose)
                singles += 1
        return poses

    def _new_pose(
        self,
        template: Template,
        homography: np.ndarray,
        matches: MatchedKeypoints,
        agree: np.ndarray,
        outlines: list[np.ndarray],
    ) -> _Pose | None:
        """The pose of ``homography`` proposed by the matches ``agree``, or None when it
        is implausible, too small to confirm, or overlaps one of ``outlines`` (to which
        an accepted pose's outline is added)."""
        params = self.params
        size = template.size
        if implausibility(homography, template.corners, params.shape) is not None:
            return None
        outline, _ = project(homography, template.corners)
        if _longer_side(outline, size) < params.confirm_min_side or any(
            quad_iou(outline, o) >= params.duplicate_iou for o in outlines
        ):
            return None
        outlines.append(outline)
        seeds = (matches.template_points[agree], matches.frame_points[agree])
        return _Pose(template, homography, seeds, matches.frame_points)

    def _confirmed(
        self, pyramid: FramePyramid, poses: list[_Pose], found: list[Detection]
    ) -> list[Detection]:
        """Detections of the proposed poses the template's pixels confirm, at most
        ``confirm_budget`` tried, those of most votes first."""
        params = self.params
        confirmed: list[Detection] = []
        for pose in sorted(poses, key=lambda p: -p.votes)[: params.confirm_budget]:
            needed = (params.confirmation.min_correlation if pose.votes > 1
                      else params.confirm_single_correlation)
            aligned = self._aligned(pose.template, pyramid, pose.homography, needed,
                                    found + confirmed)
            if aligned is None:
                continue
            correlation, homography, outline = aligned
            # The alignment must still explain the matches that proposed it: a plain
            # template can otherwise slide onto a plain part of itself or of the frame.
            moved, _ = project(homography, pose.seeds[0])
            reach = params.similarity_tolerance * np.sqrt(abs(signed_area(outline)))
            if np.any(np.linalg.norm(moved - pose.seeds[1], axis=1) > reach):
                continue
            inside = int(points_in_convex_quad(pose.matched, outline).sum())
            ratio = pose.votes / max(inside, pose.votes)
            confirmed.append(
                Detection(
                    concept=pose.template.concept,
                    template=pose.template.path,
                    corners=outline,
                    inliers=pose.votes,
                    inlier_ratio=ratio,
                    confidence=ratio * pose.votes / (pose.votes + params.half_count),
                    correlation=correlation,
                )
            )
        return confirmed

    def _searched(self, pyramid: FramePyramid, found: list[Detection]) -> list[Detection]:
        """Detections of the texture-poor templates not found yet, by correlation
        search away from the outlines found, aligned and accepted as
        ``perception.plain_search`` says. No match proposed them: the confidence is
        that of a single match's pose."""
        params = self.params
        searched: list[Detection] = []
        seen = {d.template for d in found}
        for template in self.library.templates:
            plain = self._plain.get(template.path)
            if plain is None or template.path in seen:
                continue
            for homography in plain.poses(pyramid, [d.corners for d in found + searched]):
                aligned = self._aligned(template, pyramid, homography,
                                        params.search.min_alignment, found + searched)
                if aligned is None:
                    continue
                _, refined, outline = aligned
                size = template.size
                explanation = explained_by(template.thumbnail, size, pyramid, refined,
                                           params.search)
                if not explanation.accepted(params.search):
                    continue
                searched.append(
                    Detection(
                        concept=template.concept,
                        template=template.path,
                        corners=outline,
                        inliers=0,
                        inlier_ratio=1.0,
                        confidence=1.0 / (1.0 + params.half_count),
                        correlation=explanation.correlation,
                    )
                )
        return searched

    def _aligned(
        self,
        template: Template,
        pyramid: FramePyramid,
        homography: np.ndarray,
        needed: float,
        found: list[Detection],
    ) -> tuple[float, np.ndarray, np.ndarray] | None:
        """The template's pixels aligned to the frame from ``homography``: (aligned
        correlation, refined homography, outline), or None when the correlation is
        below ``needed``, the outline implausible or smaller than ``confirm_min_side``,
        or it is an object of ``found`` again."""
        params = self.params
        size = template.size
        result = confirm(template.thumbnail, size, pyramid, homography, params.confirmation)
        if result is None or result[0] < needed:
            return None
        correlation, refined = result
        if implausibility(refined, template.corners, params.shape) is not None:
            return None
        outline, _ = project(refined, template.corners)
        if _longer_side(outline, size) < params.confirm_min_side:
            return None
        if any(
            d.concept == template.concept
            and quad_iou(d.corners, outline) >= params.duplicate_iou
            for d in found
        ):
            return None
        return correlation, refined, outline

    def _without_duplicates(self, detections: list[Detection]) -> list[Detection]:
        """Keep one detection per object: two templates of a concept may both find it."""
        kept: list[Detection] = []
        for candidate in sorted(detections, key=lambda d: (d.concept, -d.inliers)):
            if not any(
                k.concept == candidate.concept
                and quad_iou(k.corners, candidate.corners) >= self.params.duplicate_iou
                for k in kept
            ):
                kept.append(candidate)
        return kept


def _similarity(
    source: np.ndarray, target: np.ndarray, tolerance: float, iterations: int,
    confidence: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """RANSAC similarity (2x3) from (N, 2) source to target points and its inlier mask,
    or None when none was found."""
    model, agree = cv2.estimateAffinePartial2D(
        source.astype(np.float32),
        target.astype(np.float32),
        method=cv2.RANSAC,
        ransacReprojThreshold=tolerance,
        maxIters=iterations,
        confidence=confidence,
    )
    if model is None or agree is None:
        return None
    return model, agree.ravel().astype(bool)


def _keypoint_similarity(matches: MatchedKeypoints, index: int) -> np.ndarray:
    """The similarity (3x3) from template to frame pixels that one match's keypoints
    imply: their scale ratio, orientation difference and positions."""
    scale = float(matches.frame_sizes[index] / matches.template_sizes[index])
    turn = np.deg2rad(float(matches.frame_angles[index] - matches.template_angles[index]))
    rotation = scale * np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    offset = matches.frame_points[index] - rotation @ matches.template_points[index]
    return np.array([[*rotation[0], offset[0]], [*rotation[1], offset[1]], [0.0, 0.0, 1.0]])


def _longer_side(outline: np.ndarray, size: tuple[int, int]) -> float:
    """The template's longer side in the frame, by the outline's area: a thumbnail
    compared with fewer frame pixels than about its own matches any smooth patch as well
    as the plain template it shows (docs/design.md §4.2)."""
    width, height = size
    return float(np.sqrt(abs(signed_area(outline)) / (width * height)) * max(size))


def _median(values: np.ndarray) -> float:
    """``np.median`` of a non-empty 1-D array, the same value at a fraction of the
    overhead (it is taken for every pose cluster, dozens per frame)."""
    ordered = np.sort(values)
    middle = len(ordered) // 2
    return float((ordered[(len(ordered) - 1) // 2] + ordered[middle]) / 2)
