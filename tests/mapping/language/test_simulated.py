"""On simulated floors with a scripted person: language beats no language, answers help.

Layouts come from ``mapping.simulator``'s floor plan (a hallway ring, rooms off it);
the "without" labels are noisy Dirichlet draws around the truth, the "with" labels the
same distributions fused with the language evidence (``mapping.language.speaker``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mapping.language import LanguageModel, Lexicon, ViewError, view_of_map
from mapping.language.speaker import Layout, Speaker, scripted_session, simulated_layout
from mapping.topological_map import TopologicalMap

SEEDS = range(8)


@pytest.fixture(scope="module")
def sessions():
    return {questions: [scripted_session(simulated_layout(seed), seed, questions=questions)
                        for seed in SEEDS]
            for questions in (0, 3)}


def test_language_raises_label_accuracy(sessions) -> None:
    without = np.mean([s.accuracy_without for s in sessions[0]])
    described = np.mean([s.accuracy_with for s in sessions[0]])
    answered = np.mean([s.accuracy_with for s in sessions[3]])
    assert without < 0.85
    assert described > without + 0.1
    assert answered >= described
    assert sum(s.accuracy_with < s.accuracy_without for s in sessions[3]) == 0


def test_allocentric_descriptions_alone_raise_accuracy() -> None:
    runs = [scripted_session(simulated_layout(seed), seed, questions=0, egocentric_rate=0.0)
            for seed in SEEDS]
    assert np.mean([r.accuracy_with for r in runs]) > np.mean(
        [r.accuracy_without for r in runs]) + 0.1


def test_grounding_entropy_drops_after_one_to_three_answers(sessions) -> None:
    traces = np.array([trace for s in sessions[3] for trace in s.entropies])
    assert len(traces) >= 20
    mean = traces.mean(axis=0)
    assert mean[0] > 1.0  # an allocentric description alone leaves real doubt
    assert mean[1] < 0.5 * mean[0]
    assert mean[1] > mean[2] > mean[3]
    assert mean[3] < 0.3 * mean[0]
    assert np.all(traces[:, 3] <= traces[:, 0] + 1e-9)


def test_view_of_a_topological_map() -> None:
    labels = ("Office", "Hallway")

    def prior_of(objects):
        seen = objects if isinstance(objects, dict) else {d.label: 1 for d in objects}
        if seen.get("Monitor"):
            return {"Office": (0.7, 0.9), "Hallway": (0.0, 0.1)}
        return {"Office": (0.0, 0.1), "Hallway": (0.7, 0.9)}

    topological = TopologicalMap(labels, prior_of, seed=0)
    with pytest.raises(ViewError, match="no nodes"):
        view_of_map(topological)
    for odometry, objects in [((0, 0, 0), {"Sign": 1}), ((3, 0, 0), {"Sign": 1}),
                              ((3, 4, 1.57), {"Monitor": 2, "Chair": 1}),
                              ((3, 6, 1.57), {"Monitor": 1})]:
        topological.observe(odometry, objects)
    view = view_of_map(topological)
    poses, regions = topological.poses(), topological.regions()
    assert len(view.regions) == len(regions) >= 2
    for region, summary in zip(view.regions, regions, strict=True):
        nodes = poses[list(summary.nodes)]
        assert region.position == pytest.approx(nodes[:, :2].mean(axis=0))
        assert region.heading == pytest.approx(
            math.atan2(np.sin(nodes[:, 2]).mean(), np.cos(nodes[:, 2]).mean()))
        # language is weighed against the region's own objects, without language
        credal = sum(summary.credal.values())
        assert region.label_distribution == pytest.approx(
            {label: count / credal for label, count in summary.credal.items()})
        assert region.strength == pytest.approx(credal)
    assert view.pose == pytest.approx(poses[-1])
    assert len(poses) - 1 in next(r.nodes for r in regions if r.id == view.current_region)
    evidence = LanguageModel(labels).describe("this is the hallway", view)
    assert max(evidence, key=lambda e: e.weight).region_id == view.current_region


def test_regrounding_after_a_loop_closure_recovers_the_groundings(sessions) -> None:
    # The dialogue happens on a map whose regions are off by ~4 m; afterwards the model
    # re-grounds on the true positions and ends where a right map would have left it.
    drifted = [scripted_session(simulated_layout(seed), seed, questions=0, drift=4.0)
               for seed in SEEDS]
    right = sessions[0]
    assert np.mean([s.true_region_stale for s in drifted]) < np.mean(
        [s.true_region_with for s in drifted]) - 0.05
    assert [s.true_region_with for s in drifted] == pytest.approx(
        [s.true_region_with for s in right])
    assert [s.accuracy_with for s in drifted] == pytest.approx([s.accuracy_with for s in right])


def test_a_guide_speaking_as_guides_do_is_understood_the_same() -> None:
    # The same person, the same rooms and stops, but "um, on the left is Ana's lab" for
    # "Ana's office is to your left": every phrasing reads to the same relations and every
    # place word to the same label, so the dialogue ends the same.
    for seed in range(4):
        layout = simulated_layout(seed)
        plain = scripted_session(layout, seed, questions=2)
        guide = scripted_session(layout, seed, questions=2, guide=True)
        assert guide.accuracy_with == plain.accuracy_with
        assert guide.true_region_with == pytest.approx(plain.true_region_with)
        assert guide.questions_asked == plain.questions_asked


HOME_NAMES = {"Office": "Kitchen", "Classroom": "LivingRoom", "Hallway": "Hallway"}


def home_layout(seed: int) -> Layout:
    """The seed's floor with the home ontology's labels for its rooms and hallway."""
    layout = simulated_layout(seed)
    return replace(layout, labels=tuple(HOME_NAMES[label] for label in layout.labels),
                   truth={rid: HOME_NAMES[label] for rid, label in layout.truth.items()},
                   baseline={rid: {HOME_NAMES[k]: p for k, p in row.items()}
                             for rid, row in layout.baseline.items()})


def test_a_guide_in_a_home_speaks_of_its_places_in_the_home_s_words() -> None:
    layout = home_layout(0)
    home = Lexicon(layout.labels)
    speaker = Speaker(layout, guide=np.random.default_rng(3))
    for room in layout.rooms:
        word = speaker.name_of(room).split("'s ", 1)[1]
        assert word in home.words_for(layout.truth[room])
    assert Speaker(layout).name_of(layout.rooms[0]).endswith(
        ("'s kitchen", "'s living room"))
    # and what the guide says of it labels the home's rooms as the office building's
    for seed in range(3):
        office, house = simulated_layout(seed), home_layout(seed)
        plain = scripted_session(office, seed, questions=2, guide=True)
        homely = scripted_session(house, seed, questions=2, guide=True)
        assert homely.accuracy_with > homely.accuracy_without
        assert homely.accuracy_with >= plain.accuracy_with - 0.15
