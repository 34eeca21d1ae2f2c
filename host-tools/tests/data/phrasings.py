#!/usr/bin/env python3
"""Writes phrasings.jsonl: instructions phrased the way people talk, each with its expected parse.

The set measures the rules parser on phrasings it was not written from: its own word lists
(objects, colours outside the suite's, verbs, wrappers, relation wordings) live here and
nothing is imported from the parser's lexicon. Deterministic: a fixed seed, a fixed order.

    python3 host-tools/tests/data/phrasings.py > host-tools/tests/data/phrasings.jsonl
"""

import json
import random

SEED = 13
N = 400

COLOURS = [
    "pink", "beige", "teal", "maroon", "olive", "turquoise", "lavender", "navy", "coral",
    "ivory", "mustard", "crimson", "khaki", "magenta", "silver", "gold", "black", "violet",
    "lime", "peach", "tan", "charcoal", "light blue", "dark green", "blue", "red", "white",
]
SHAPES = [
    "triangle", "cup", "plate", "mug", "block", "star", "pyramid", "sphere", "disc", "prism",
    "cone", "tray", "jar", "spoon", "bottle", "crate", "lid", "tile", "peg", "cylinder",
    "bowl", "cube", "ring", "tennis ball", "coffee mug", "paper cup", "wooden spoon",
    "toy car", "soap dish", "cereal box", "marker", "sponge",
]
SIZES = ["small", "large", "big", "tiny", "little"]
# Names with "and" inside, kept whole by the parser.
AND_NAMES = ["black and white mug", "red and yellow block", "blue and green striped towel"]

VERBS = [
    "put", "place", "move", "set", "drop", "bring", "slide", "push", "position", "leave",
    "get", "shift", "carry", "lay",
]

# (opening, closing): politeness and wrappers around the command.
OPENINGS = [
    "", "please ", "please, ", "could you ", "can you ", "would you ", "could you please ",
    "can you please ", "i'd like you to ", "I\u2019d like you to ", "i would like you to ",
    "i want you to ", "i want to ", "now ", "now, ", "then ", "now please ",
]
CLOSINGS = [
    "", " please", ", please", ", thanks", " thanks", ", thank you", " thank you", " now",
    ".", "!", ", thanks!", ". Thank you.", ", please.", " for me", ", please and thank you",
]
QUESTION_OPENINGS = ["could you ", "can you ", "would you ", "could you please ", "can you please "]

# Relation wordings with the canonical predicate (image frame: behind = above, in front =
# below).
SINGLE = [
    ("to the left of", "left"), ("left of", "left"), ("on the left side of", "left"),
    ("on the left-hand side of", "left"), ("to the right of", "right"), ("right of", "right"),
    ("on the right side of", "right"), ("behind", "above"), ("in back of", "above"),
    ("at the back of", "above"), ("above", "above"), ("in front of", "below"),
    ("at the front of", "below"), ("below", "below"), ("next to", "close"), ("near", "close"),
    ("close to", "close"), ("beside", "close"), ("right next to", "close"),
    ("just behind", "above"), ("far from", "far"), ("away from", "far"),
    ("far away from", "far"), ("in", "in"), ("into", "in"), ("on", "in"),
    ("on top of", "in"), ("inside", "in"), ("in the middle of", "center"),
    ("at the center of", "center"),
]
DIAGONALS = [
    ("behind and to the left of", "above-left"), ("behind and left of", "above-left"),
    ("behind and to the right of", "above-right"), ("behind and right of", "above-right"),
    ("in front of and to the left of", "below-left"), ("in front and to the right of", "below-right"),
    ("in front and to the left of", "below-left"), ("above and to the left of", "above-left"),
    ("below and to the right of", "below-right"), ("to the left of and behind", "above-left"),
    ("to the right and in front of", "below-right"), ("to the left and behind", "above-left"),
    ("left of and in front of", "below-left"), ("to the right of and behind", "above-right"),
    ("at the back left corner of", "above-left"), ("to the front right of", "below-right"),
    ("at the back-right of", "above-right"), ("to the front-left of", "below-left"),
    ("diagonally behind and to the right of", "above-right"),
    ("to the upper left of", "above-left"), ("to the lower right of", "below-right"),
    ("left and behind", "above-left"), ("right and in front of", "below-right"),
    ("just behind and to the left of", "above-left"),
]
# How two or three relations are joined.
JOIN2 = [
    " and ", ", and ", ", ", " but ", ", but ", " and then ", ", then ", " then ", " and also ",
    " but also ", " and {verb} it ", ", then {verb} it ", " as well as ",
]
JOIN3 = [(", ", " and "), (", ", ", and "), (", ", ", "), (", ", " but "), (" and ", " and ")]


def name(rng, with_size=True):
    if rng.random() < 0.04:
        return rng.choice(AND_NAMES)
    words = []
    if with_size and rng.random() < 0.2:
        words.append(rng.choice(SIZES))
    words.append(rng.choice(COLOURS))
    words.append(rng.choice(SHAPES))
    return " ".join(words)


def article(rng):
    return "the " if rng.random() < 0.85 else "a "


def relations(rng, count, diagonal=None):
    """`count` relations with distinct references, as (wording, reference, predicate)."""
    out = []
    used = set()
    for k in range(count):
        ref = name(rng)
        while ref in used:
            ref = name(rng)
        used.add(ref)
        if k == 0 and diagonal is not None:
            wording, pred = diagonal
        else:
            wording, pred = rng.choice(SINGLE + DIAGONALS[:6])
        out.append((wording, ref, pred))
    return out


def body(rng, verb, rels, join2=None, join3=None, shared=False, particle=""):
    source = name(rng)
    while source in {r for _, r, _ in rels}:
        source = name(rng)
    parts = [f"{w} {article(rng)}{r}" for w, r, _ in rels]
    target = [[r, p] for _, r, p in rels]
    if shared:
        # Another reference for the first relation's predicate: "far from the X and the Y".
        extra = name(rng)
        while extra in {r for _, r, _ in rels} or extra == source:
            extra = name(rng)
        parts[0] += f" and the {extra}"
        target.insert(1, [extra, rels[0][2]])
    if len(parts) == 1:
        text = parts[0]
    elif len(parts) == 2:
        text = parts[0] + (join2 or " and ").format(verb=verb) + parts[1]
    else:
        a, b = join3 or (", ", " and ")
        text = parts[0] + a + parts[1] + b + parts[2]
    return f"{verb} {article(rng)}{source}{particle} {text}", source, target


def wrap(rng, text, opening=None, closing=None):
    if opening is None:
        opening = rng.choice(OPENINGS)
    if closing is None:
        closing = rng.choice(CLOSINGS)
        if opening in QUESTION_OPENINGS and rng.random() < 0.6:
            closing = rng.choice(["?", ", please?", " please?", "? Thanks"])
    s = opening + text + closing
    if rng.random() < 0.5:
        s = s[0].upper() + s[1:]
    return s


def line(instruction, verb, source, target):
    return {
        "instruction": instruction,
        "parse": {"action": verb, "source": source, "target": target},
    }


def main():
    rng = random.Random(SEED)
    out = []

    def add(count=None, verb=None, diagonal=None, join2=None, join3=None, shared=False,
            opening=None, closing=None, particle=""):
        verb = verb or rng.choice(VERBS)
        if count is None:
            count = rng.choice([1, 1, 2, 2, 3])
        rels = relations(rng, count, diagonal)
        text, source, target = body(rng, verb, rels, join2, join3, shared, particle)
        out.append(line(wrap(rng, text, opening, closing), verb, source, target))

    # Every opening and every closing, three times each.
    for o in OPENINGS:
        for _ in range(3):
            add(opening=o)
    for c in CLOSINGS:
        for _ in range(3):
            add(closing=c)
    # Every verb, four times.
    for v in VERBS:
        for _ in range(4):
            add(verb=v)
    # Every list form.
    for j in JOIN2:
        for _ in range(5):
            add(count=2, join2=j)
    for j in JOIN3:
        for _ in range(5):
            add(count=3, join3=j)
    for _ in range(8):
        add(count=rng.choice([1, 2]), shared=True)
    # "set the mug down next to the bowl".
    for v in ["set", "put", "lay"]:
        for _ in range(3):
            add(verb=v, particle=" down")
    # Every diagonal, three times.
    for d in DIAGONALS:
        for _ in range(3):
            add(count=rng.choice([1, 1, 2]), diagonal=d)
    # The rest: everything mixed.
    while len(out) < N:
        add()
    for item in out:
        print(json.dumps(item, ensure_ascii=False))


if __name__ == "__main__":
    main()
