"""Language: guide sentences read, label accuracy without/with language, misnamed places.

Table 1: the guide-sentence corpus (``benchmarks.guide_corpus``), per part (tuning,
held-out, second and third held-out): parse rate and structure accuracy of the descriptions, the
label of their place words, the refusal rate of what describes no place (chit-chat,
idioms, other floors, questions, routes), and CPU time per sentence. Table 2: label
accuracy on seeded layouts with a scripted person (``mapping.language.speaker``)
without language, with descriptions, with up to 3 answers each, with allocentric
descriptions only, and with the person speaking as a guide. Table 3: grounding entropy
after 0-3 answers. Table 4: the dialogue
on a map off by ``DRIFT`` metres, stale and regrounded. Table 5: one wrong description
said standing in a room of a real map (bundled ontology, credal classifier), by how
many of its stops saw objects (docs/benchmarks.md, "language").
"""

from __future__ import annotations

import contextlib
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from benchmarks.guide_corpus import LATER_PARTS, PARTS, Outcome, load, read_part
from credal.labels import label_intervals, region_labels
from mapping.filter import FilterSettings
from mapping.label_prior import Objects
from mapping.language import (
    DescriptionError,
    LabelEvidence,
    LanguageModel,
    Lexicon,
    MapView,
    understand,
    view_of_map,
)
from mapping.language.speaker import SessionResult, scripted_session, simulated_layout
from mapping.simulation import simulate
from mapping.simulator import Tour, simulate_tour
from mapping.topological_map import TopologicalMap
from ontology import default_ontology

SEEDS = range(30)
DRIFTS = (2.0, 4.0)
MISNAMED_TOURS = (("sample ring", 0), ("sample ring", 1), ("sample ring", 2),
                  ("long_corridor", 0), ("twin_corridors", 0))
HELD_OUT_TOURS = (("sample ring", 3), ("sample ring", 4), ("long_corridor", 1),
                  ("twin_corridors", 1), ("identical_offices", 0), ("lobby_wings", 0),
                  ("suites_open_plan", 0))
"""Tours the description weighting was not tuned on (reported apart)."""
STOPS = 60
FIXED_WEIGHT = 5.0
"""For comparison: a description worth 5 pseudo-counts, spread by its grounding, whatever
the map has seen."""


def run(questions: int, egocentric_rate: float = 0.3, drift: float = 0.0,
        guide: bool = False) -> list[SessionResult]:
    return [scripted_session(simulated_layout(seed), seed, questions=questions,
                             egocentric_rate=egocentric_rate, drift=drift, guide=guide)
            for seed in SEEDS]


def mean(results: list[SessionResult], field: str) -> float:
    return float(np.mean([getattr(result, field) for result in results]))


def corpus_table() -> None:
    print(f"{'corpus part':<12}{'sentences':>10}{'parse':>8}{'structure':>11}{'labels':>8}"
          f"{'refused':>9}{'columns':>9}{'us/sent':>9}")
    for part in (*PARTS, *LATER_PARTS):
        started = time.process_time()
        outcomes = read_part(part)
        per_sentence = (time.process_time() - started) / len(outcomes) * 1e6
        descriptions = [o for o in outcomes if not o.expected_refusal]
        refusals = [o for o in outcomes if o.expected_refusal]
        labelled = [o for o in descriptions if o.label_right is not None]
        print(f"{part:<12}{len(outcomes):>10}"
              f"{_share(o.structure is not None for o in descriptions):>8.3f}"
              f"{_share(o.right for o in descriptions):>11.3f}"
              f"{_share(o.label_right for o in labelled):>8.3f}"
              f"{_share(o.right for o in refusals):>9.3f}"
              f"{_share(_has_column(o) for o in outcomes if o.error):>9.3f}"
              f"{per_sentence:>9.0f}")
    print("(parse, structure, labels: of the descriptions; refused: of the sentences that "
          "describe no place; columns: refusals whose column is inside the sentence)")
    kinds = Counter(o.error.kind for part in (*PARTS, *LATER_PARTS) for o in read_part(part)
                    if o.expected_refusal and o.error is not None)
    print("refusals by kind:", ", ".join(f"{k} {n}" for k, n in kinds.most_common()))
    print(f"speed: {_warm_speed():.0f} us CPU a sentence, warm (understand, median of 5)")


def _share(flags) -> float:
    values = [bool(flag) for flag in flags]
    return float(np.mean(values)) if values else float("nan")


def _has_column(outcome: Outcome) -> bool:
    assert outcome.error is not None
    return 1 <= outcome.error.column <= len(outcome.entry["text"]) + 1


def _warm_speed() -> float:
    texts = [entry["text"] for entry in load("tuning")]
    lexicon = Lexicon(tuple(region_labels(default_ontology())))
    runs = []
    for _ in range(5):
        started = time.process_time()
        for text in texts:
            with contextlib.suppress(DescriptionError):
                understand(text, lexicon, set())
        runs.append((time.process_time() - started) / len(texts) * 1e6)
    return float(np.median(runs))


def misnamed_table() -> None:
    """One wrong "this is the <other label>" said in each room of real maps, on the
    tours the weighting was tuned on and on held-out ones; and a right one in each room."""
    ontology = default_ontology()
    labels = tuple(region_labels(ontology))

    def prior_of(objects: Objects) -> dict[str, tuple[float, float]]:
        return dict(label_intervals(ontology, objects).intervals)

    for name, tours in (("tuning tours", MISNAMED_TOURS), ("held-out tours", HELD_OUT_TOURS)):
        rows: dict[str, list[tuple[bool, ...]]] = {}
        described: list[tuple[bool, ...]] = []
        for family, seed in tours:
            tour = simulate_tour(seed) if family == "sample ring" else simulate(family, seed)
            misnamed, said = _misnamed(tour, labels, prior_of)
            for stops, flipped in misnamed:
                rows.setdefault(_bucket(stops), []).append(flipped)
            described += said
        print(f"{name}: {', '.join(f'{family} {seed}' for family, seed in tours)}")
        print(f"{'stops with objects':<20}{'rooms':>7}{'flipped':>9}{'unpooled':>10}"
              f"{'fixed 5':>9}")
        for bucket in ("1", "2", "3-4", "5+"):
            if bucket in rows:
                weighed, unpooled, fixed_weight = np.mean(rows[bucket], axis=0)
                print(f"{bucket:<20}{len(rows[bucket]):>7}{weighed:>9.2f}{unpooled:>10.2f}"
                      f"{fixed_weight:>9.2f}")
        without, pooled, alone = np.sum(described, axis=0)
        print(f"rooms labelled right: {without} of {len(described)} without language, "
              f"{pooled} with one right description in each ({alone} unpooled)")
    print("(rooms the map labels right without language; one wrong description said "
          "standing in each by a new speaker; flipped: the wrong label wins; unpooled: "
          "the same report weighed as if no stop had seen into the room; fixed 5: a "
          "description worth 5 pseudo-counts whatever the map has seen)")


def _bucket(stops: int) -> str:
    return "1" if stops <= 1 else "2" if stops == 2 else "3-4" if stops <= 4 else "5+"


def _misnamed(tour: Tour, labels: tuple[str, ...],
              prior_of: Callable[[Objects], dict[str, tuple[float, float]]]
              ) -> tuple[list[tuple[int, tuple[bool, ...]]], list[tuple[bool, ...]]]:
    """Per room the map labels right: its stops that saw objects, and whether one wrong
    description flips it (weighed, weighed unpooled, fixed weight); per room: whether it
    is labelled right without language, with one right description (weighed, unpooled)."""
    topological_map = TopologicalMap(labels, prior_of, seed=0,
                                     settings=FilterSettings(particles=4))
    frames = tour.frames[:STOPS]
    for frame in frames:
        topological_map.observe_frame(frame)
    view = view_of_map(topological_map)
    poses = topological_map.poses()
    misnamed, described = [], []
    for summary in topological_map.regions():
        truth = Counter(truth.label for n in summary.nodes
                        if (truth := frames[n].truth) is not None).most_common(1)
        if not truth or truth[0][0] == "Hallway":
            continue
        x, y, theta = (float(v) for v in poses[max(summary.nodes)])
        standing = MapView(view.regions, (x, y, theta), summary.id)
        unpooled = MapView(tuple(replace(r, views=0) for r in view.regions), (x, y, theta),
                           summary.id)
        said = f"this is the {_word(truth[0][0])}"
        described.append((summary.label == truth[0][0], *(
            _label_with(topological_map, LanguageModel(labels).describe(said, seen),
                        summary.id) == truth[0][0] for seen in (standing, unpooled))))
        if summary.label != truth[0][0]:
            continue
        wrong = next(label for label in labels if label not in (truth[0][0], "Hallway"))
        model = LanguageModel(labels)
        weighed = model.describe(f"this is the {_word(wrong)}", standing)
        [grounding] = model.groundings(standing).values()
        assert grounding.posterior is not None
        fixed = [LabelEvidence(region, wrong, FIXED_WEIGHT * p)
                 for region, p in grounding.posterior.items() if p > 0.0]
        alone = LanguageModel(labels).describe(f"this is the {_word(wrong)}", unpooled)
        flipped = tuple(_label_with(topological_map, evidence, summary.id) == wrong
                        for evidence in (weighed, alone, fixed))
        seen = sum(1 for n in summary.nodes if frames[n].objects)
        misnamed.append((seen, flipped))
    return misnamed, described


def _word(label: str) -> str:
    """The first word the label's places file has for it."""
    return Lexicon((label,)).words_for(label)[0]


def _label_with(topological_map: TopologicalMap, evidence: list[LabelEvidence],
                region: int) -> str:
    """The region's most probable label with ``evidence`` as the map's language."""
    topological_map.set_language_evidence(evidence)
    after = topological_map.label_distribution(region)
    topological_map.set_language_evidence([])
    return max(after, key=after.__getitem__)


def main() -> None:
    started = time.perf_counter()
    corpus_table()
    print()
    described, answered = run(0), run(3)
    allocentric = run(0, egocentric_rate=0.0)
    guide, guide_answered = run(0, guide=True), run(3, guide=True)
    print(f"{len(SEEDS)} seeded layouts, {len(simulated_layout(0).truth)} regions each")
    print(f"{'label accuracy':<38}{'value':>8}")
    print(f"{'without language':<38}{mean(described, 'accuracy_without'):>8.3f}")
    print(f"{'with descriptions':<38}{mean(described, 'accuracy_with'):>8.3f}")
    print(f"{'with descriptions + <=3 answers':<38}{mean(answered, 'accuracy_with'):>8.3f}")
    print(f"{'allocentric descriptions only':<38}{mean(allocentric, 'accuracy_with'):>8.3f}")
    print(f"{'guide phrasings, descriptions':<38}{mean(guide, 'accuracy_with'):>8.3f}")
    print(f"{'guide phrasings, + <=3 answers':<38}{mean(guide_answered, 'accuracy_with'):>8.3f}")
    asked = np.mean([r.questions_asked for r in answered])
    print(f"questions worth asking: {asked:.1f} a layout (at most 3 after each allocentric "
          "description)")
    print()
    traces = np.array([trace for result in answered for trace in result.entropies])
    print(f"grounding entropy (bits) over {len(traces)} allocentric descriptions")
    print(f"{'chances':<10}{'mean':>8}{'median':>8}")
    for k in range(traces.shape[1]):
        print(f"{k:<10}{traces[:, k].mean():>8.3f}{np.median(traces[:, k]):>8.3f}")
    print(f"P(true room): {mean(described, 'true_region_with'):.3f} after the description, "
          f"{mean(answered, 'true_region_with'):.3f} after the answers")
    print()
    print(f"{'drift (m)':<10}{'acc stale':>10}{'acc reground':>14}"
          f"{'P(true) stale':>15}{'P(true) reground':>18}")
    for drift in DRIFTS:
        drifted = run(0, drift=drift)
        print(f"{drift:<10.1f}{mean(drifted, 'accuracy_stale'):>10.3f}"
              f"{mean(drifted, 'accuracy_with'):>14.3f}{mean(drifted, 'true_region_stale'):>15.3f}"
              f"{mean(drifted, 'true_region_with'):>18.3f}")
    print()
    misnamed_table()
    print(f"({time.perf_counter() - started:.1f} s)")


if __name__ == "__main__":
    main()
