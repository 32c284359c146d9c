"""Perception: template objects found in camera frames, as evidence for classification.

One job per module (docs/architecture.md lists them). Nothing is imported here, so
``import perception.continuity`` does not load OpenCV.
"""
