"""Perception: template objects found in camera frames, as evidence for classification.

One job per module:

* ``images``: reading frames and templates, with a specific error per bad file;
  ``limits``: the largest image decoded;
* ``features``: SIFT keypoints; ``cache``: template features on disk;
* ``library``: the template folder (one sub-folder per concept);
* ``matching``: FLANN + ratio test, RANSAC; ``hough``: pose clustering;
  ``geometry``: outline sanity and overlap;
* ``detector``: detections (concept, outline, inliers, confidence) and counts;
* ``likelihoods``: detections -> ``credal.objects.ObjectEvidence`` with likelihoods;
* ``continuity``: areas along a frame sequence;
* ``relative``: frame-to-frame matching for loop closures;
* ``synthetic``: seeded test scenes from bundled photos, and their scoring.

Nothing is imported here, so ``import perception.continuity`` does not load OpenCV.
"""
