"""The words and phrases the normaliser knows: English, not any ontology's vocabulary.

Patterns are written compactly: words separated by spaces, alternatives by ``|``, a
space inside an alternative as ``_``, an optional word in ``[...]``; ``<path>`` is a
hall ("the hall", "this long east corridor"), ``<num>`` a count ("two", "3", "a couple
of"), ``<ord>`` an ordinal ("second", "3rd", "next"). Every table and why it holds what
it holds: docs/design.md §7.1.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from itertools import product

from mapping.language.sentences import Relation

PATH_WORDS = frozenset({"hall", "hallway", "corridor", "passage", "passageway", "walkway",
                        "aisle", "wing"})
"""Words of a way along which one walks: "down the PATH", "across the PATH", "at the end
of the PATH" are understood along such a way only."""

NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
           "eight": 8, "nine": 9, "ten": 10, "a_couple_of": 2, "a_couple": 2, "a_few": 3,
           "several": 3}
ORDINALS = {"first": 1, "1st": 1, "next": 1, "second": 2, "2nd": 2, "third": 3, "3rd": 3,
            "fourth": 4, "4th": 4, "fifth": 5, "5th": 5, "sixth": 6, "6th": 6}

ARTICLES = frozenset({"the", "a", "an", "some", "any", "several", "many"})
"""Words that open a noun phrase and are not part of its name (quantifiers included:
"there are two classrooms" speaks of classrooms)."""

MARKERS = ("okay|ok|okey|alright|all_right|so|and|um|umm|uh|uhh|er|erm|hmm|well|now|then|oh"
           "|ah|also|yeah|yes|yep|great|good|cool|perfect|anyway|right|next|first|finally"
           "|lastly|look|see|listen|hey|welcome|moving_on|and_then|and_now|so_now|now_then"
           "|so_then|and_finally|last_but_not_least|as_you_can_see|as_you_see"
           "|if_you_look|if_you_look_around")
"""Discourse markers a sentence may start with (several, with or without commas)."""

MARKERS_NEEDING_COMMA = frozenset({"right", "next", "first", "look", "see", "welcome",
                                   "listen", "great", "good", "cool", "perfect", "yes"})
"""Markers that are words of the sentence unless a comma follows them ("next to the
kitchen is ...", "welcome to the lab", "right behind you is ...")."""

FILLERS = ("um|umm|uh|uhh|er|erm|hmm|basically|actually|really|just|also|currently|now"
           "|standing|sitting|located|situated|probably|then|still|immediately|directly"
           "|you_know|i_think|i_believe|i_guess|pretty_much|more_or_less|quite"
           "|right_now|just_now|at_the_moment")
"""Words dropped wherever they are: hesitations, adverbs, the verbs of "is located"."""

PARTICIPLES = frozenset({"standing", "sitting", "located", "situated"})
"""Fillers that are the verb of "is located next to ..." but a word of a place's name
before a noun ("the sitting room", "the standing desks")."""

OVER_BEFORE = frozenset({"on", "to", "by", "at", "near", "next", "beside", "behind", "in",
                         "past", "beyond"})
""""over" before one of these only points ("over on the left", "over by the lifts");
before a path it is a relation ("over the hall"), before "there" a gesture."""

INTENSIFIER_TRIGGERS = frozenset({
    "behind", "next", "in", "on", "at", "by", "beside", "across", "around", "round",
    "down", "up", "past", "beyond", "after", "opposite", "near", "here", "there", "outside",
    "inside", "over", "ahead", "along", "between", "to", "through", "off", "facing"})
""""right" and "there" before one of these words only point ("right behind you",
"right there on the left"); elsewhere they are words ("the right wing")."""

TAGS = ("okay|ok|right|yes|yeah|you_see|see|as_you_can_see|as_well|too|by_the_way"
        "|for_example|then|now|alright")
"""Tags a sentence may end with ("..., okay?", "..., you see")."""

QUESTION_WORDS = frozenset({
    "where", "what", "which", "who", "whose", "how", "why", "when", "is", "are", "am",
    "do", "does", "did", "can", "could", "would", "will", "shall", "should", "may",
    "might", "have", "has"})
ROUTE_WORDS = frozenset({
    "go", "turn", "walk", "head", "take", "follow", "continue", "keep", "come", "proceed",
    "enter", "pass", "cross", "stop", "wait", "move", "drive", "return", "let", "bear"})
"""First words of a route or a request ("turn left at the kitchen", "follow me")."""

CONTRACTIONS = {
    "here's": ("here", "is"), "there's": ("there", "is"), "there're": ("there", "are"),
    "we're": ("we", "are"), "you're": ("you", "are"), "they're": ("they", "are"),
    "i'm": ("i", "am"), "you'll": ("you", "will"), "we'll": ("we", "will"),
    "it's": ("it", "is"), "that's": ("that", "is"), "what's": ("what", "is"),
    "where's": ("where", "is"), "who's": ("who", "is"), "let's": ("let", "us"),
    "we've": ("we", "have"), "you've": ("you", "have"), "it'll": ("it", "will"),
    "this'll": ("this", "will"), "that'll": ("that", "will"), "here're": ("here", "are"),
    "this's": ("this", "is"), "how's": ("how", "is"),
}
ABBREVIATIONS = ("Dr.", "Prof.", "Mr.", "Mrs.", "Ms.", "St.", "Mt.", "Rev.", "Sr.", "Jr.")
"""Abbreviations whose period is part of the word ("Dr. Chen's lab")."""

ROBOT_WORDS = ("you|me|us|yourself|where_we_are|where_you_are|where_i_am")
"""Landmark phrases that mean the robot (with "here", its own token)."""


@dataclass(frozen=True)
class RelationPhrase:
    """What a relation phrase means: the relation, and what may follow it.

    ``follows`` is ``robot`` (nothing: the robot is the landmark), ``landmark`` (a
    landmark must follow), ``optional`` (an optional "from"/"to" landmark), or ``two``
    ("between A and B"). ``count`` is the door count of DOORS phrases.
    """

    relation: Relation
    follows: str
    count: int | None = None


_SIDE = "left|left-hand|left_hand|lefthand"
_OWNER = "the|your|my|our"


def _side_phrases(side: str, relation: Relation) -> list[tuple[str, RelationPhrase]]:
    words = _SIDE.replace("left", side)
    robot, landmark = RelationPhrase(relation, "robot"), RelationPhrase(relation, "landmark")
    return [
        (f"on|to {_OWNER} {words} [side]", robot),
        (f"[on|to] [the] {words} [side] of", landmark),
    ]


def _phrases() -> list[tuple[str, RelationPhrase]]:
    r = RelationPhrase
    return [
        *_side_phrases("left", Relation.LEFT),
        *_side_phrases("right", Relation.RIGHT),
        ("ahead|up_ahead|straight_ahead|dead_ahead|straight_on|in_front", r(Relation.FRONT,
                                                                           "robot")),
        ("in_front_of|ahead_of|straight_ahead_of|at_the_front_of", r(Relation.FRONT,
                                                                     "landmark")),
        ("behind|in_back_of|at_the_back_of", r(Relation.BEHIND, "landmark")),
        ("near|near_to|close_to|by|nearby_to|not_far_from|not_too_far_from"
         "|not_very_far_from|in_the_vicinity_of|a_short_walk_from|close_by_to",
         r(Relation.NEAR, "landmark")),
        ("nearby|close_by|near_by|not_far|not_far_away|not_too_far|not_very_far"
         "|around_here|close|somewhere_near_here|in_the_area",
         r(Relation.NEAR, "robot")),
        ("next_to|beside|adjacent_to|alongside|next_door_to", r(Relation.NEXT, "landmark")),
        ("next_door|next_door_but_zero", r(Relation.NEXT, "robot")),
        ("far_from|far_away_from|a_long_way_from|a_long_way_away_from|far_off_from",
         r(Relation.FAR, "landmark")),
        ("far_away|a_long_way_away|a_long_way_off|far_off|far|a_long_way",
         r(Relation.FAR, "robot")),
        ("[a_bit|a_little] [further|farther] down|up|along <path>", r(Relation.DOWN,
                                                                       "optional")),
        ("further|farther down|along|on", r(Relation.DOWN, "optional")),
        ("a_bit|a_little further|farther", r(Relation.DOWN, "optional")),
        ("[down] at the [far|other|very] end of <path>", r(Relation.END, "robot")),
        ("[down] at the [far|other|very] end", r(Relation.END, "robot")),
        ("all the way down|along [<path>]", r(Relation.END, "robot")),
        ("all the way at the end", r(Relation.END, "robot")),
        ("all the way at the end of <path>", r(Relation.END, "robot")),
        ("the last door|room|office|one", r(Relation.END, "robot")),
        ("across_from|opposite|opposite_of|opposite_to|facing|directly_opposite",
         r(Relation.ACROSS, "landmark")),
        ("across|over <path>", r(Relation.ACROSS, "optional")),
        ("on the other|opposite side of <path>", r(Relation.ACROSS, "optional")),
        ("across_the_way", r(Relation.ACROSS, "robot")),
        ("<num> door|doors [down|along|away|up|further|farther] [<path>]",
         r(Relation.DOORS, "optional")),
        ("the <ord> door|room|office|one", r(Relation.DOORS, "optional")),
        ("next_door_but_one", r(Relation.DOORS, "robot", 2)),
        ("around|round the corner", r(Relation.CORNER, "optional")),
        ("past|beyond|after|further_than|farther_than", r(Relation.PAST, "landmark")),
        ("in|inside|within|on|off", r(Relation.IN, "landmark")),
        ("between|in_between", r(Relation.BETWEEN, "two")),
    ]


RELATION_PHRASES: tuple[tuple[str, RelationPhrase], ...] = tuple(_phrases())

FLOOR_PHRASES = (
    "upstairs|downstairs|above|below|beneath|outside|outdoors|overhead",
    "up|down the stairs|stairway|staircase|steps",
    "up|down a|one|another floor|level|flight",
    "<num>|a|one floor|floors|level|levels up|down|above|below|higher|lower",
    "on|at the ground|top|upper|lower|next|other|bottom|first|second|third|fourth|fifth"
    "|sixth|1st|2nd|3rd|4th|5th|6th floor|level",
    "on|at floor|level <num>|0|1|2|3|4|5|6|7|8|9",
    "on|at another|a_different floor|level",
    "on the floor above|below",
    "in|into the basement|cellar",
    "on the roof|rooftop|mezzanine",
    "in another|the_other|the_next building",
    "across the street|road",
    "take the elevator|lift|stairs",
)
"""Places a one-floor map cannot hold: another floor, another building, outdoors."""

POINTING_PHRASES = (
    "over there", "over_yonder", "that|this way", "down|up|back|out|in there",
    "that one", "those ones",
)
"""Phrases that point with a gesture the robot cannot see."""
POINTING_STARTS = ("that is|would_be|will_be|was", "those are")

COPULAS = ("is|are|am|sits|lies|stands|was", "will|would|should|must|might|may|can be",
           "can|could be found", "is|are found", "is_going_to_be|are_going_to_be")
THERE_IS = ("there is|are|was", "there will|would|should|might|must be")
FIND = ("you|we will|can|would see|find|notice", "you|we have [got]", "you|we see",
        "you|we will come to", "you|we come to")
EGO_INTROS = (
    "this_is|this_here_is|this_would_be|this_will_be|these_are",
    "here is|are", "here we|you have [got]", "here you|we will find|see",
    "here we|you are in|at|inside", "welcome [back] to",
    "we|you are|will_be in|at|inside", "i am|will_be in|at|inside", "we|you have [got]",
    "we|you are entering|walking_into|coming_into|stepping_into|going_into",
)
"""Openings that say the robot is in the place that follows ("we are in NP")."""
NAMING_INTROS = ("this is called|named", "this is known as", "this is what we call",
                 "they|people|we|everyone call|calls this")
"""Openings that give the robot's place a name ("this is called the Fishbowl")."""
SUBJECT_NAMING = ("is called|named", "is known as", "is what we call")
"""What follows "this room" (any words after "this") when it names the place."""
SUBJECT_EGO = ("is", "would|will be")
"""What follows "this room" when it says what the place is ("this room is the lab")."""


def expand(pattern: str) -> Iterator[tuple[str, ...]]:
    """Every word sequence a compact pattern stands for (see the module docstring)."""
    slots: list[list[tuple[str, ...]]] = []
    for slot in pattern.split():
        optional = slot.startswith("[") and slot.endswith("]")
        choices = [tuple(choice.split("_")) for choice in slot.strip("[]").split("|")]
        slots.append([(), *choices] if optional else choices)
    for combination in product(*slots):
        yield tuple(word for part in combination for word in part)
