"""Giver styles: the people who write the synthetic instructions, each with habits of their own.

Real instruction givers differ in how much they say, how carefully they punctuate, which words they
misspell, whether they count doors or turn at halls, and how often they leave out what the map makes
obvious. A `Style` holds one giver's settings; `make_givers` draws several dozen of them from a seed,
so the `giver` cross-validation partition meets phrasing it has not seen.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

KEYWORD_TYPOS: dict[str, tuple[str, ...]] = {
    "left": ("lfet", "letf", "lef", "leftt", "lefft", "keft"),
    "right": ("rigth", "rite", "rght", "righ", "rihgt", "riht", "rigt", "ritgh"),
    "first": ("frist", "fisrt", "firts", "firt", "fist"),
    "second": ("secound", "secnd", "seccond", "scond", "secnod", "seocnd", "secon"),
    "third": ("thrid", "therd", "thirx", "thir", "tird"),
    "last": ("lsat", "lats", "lasst", "las"),
    "next": ("nxt", "nex", "enxt"),
    "door": ("dor", "doore", "dorr", "dooor", "odor"),
    "doors": ("dors", "doores", "doros"),
    "doorway": ("doorwya", "dorway", "doorwy", "doroway"),
    "room": ("rom", "roon", "rooom"),
    "hall": ("hal", "hlal", "hll"),
    "hallway": ("halway", "hallwya", "hallawy", "hallwy", "hlalway"),
    "corridor": ("coridor", "corrider", "corridoor"),
    "farthest": ("fathest", "fartherst", "farthes"),
    "nearest": ("nearst", "neares"),
    "enter": ("entr", "enetr"),
    "straight": ("strait", "staight", "straigth"),
    "turn": ("trun", "tunr"),
    "end": ("edn", "ned"),
    "through": ("thru", "throught"),
    "until": ("untill", "unitl"),
}
"""Keywords a giver may misspell, with the misspellings real people produce (swaps, drops, doubles)."""


@dataclass(frozen=True, slots=True)
class Style:
    """One giver's habits. Rates are probabilities per opportunity; multipliers scale a corpus knob."""

    id: str
    seed: int
    weight: float
    """Relative number of instructions this giver writes (some people answer more often)."""
    habit: float
    """Dirichlet concentration of phrase choices: small = the giver repeats a few favourite phrasings."""
    verbosity: float
    """Multiplier on clauses that describe no action (inside and between segments)."""
    chatty: float
    """Multiplier on non-action text outside segments (greetings, room descriptions, sign-offs)."""
    typo_rate: float
    """Probability that one keyword occurrence is misspelled (times the corpus `noise` knob)."""
    typos: tuple[tuple[str, str], ...]
    """This giver's own misspelling of each keyword (people repeat their typos)."""
    punctuation: float
    """Probability of writing a punctuation mark where a careful writer would (commas, periods)."""
    lowercase: bool
    """Never capitalises sentence starts."""
    texting: float
    """Probability of writing `u`/`ur` for `you`/`your`."""
    digits: float
    """Probability of writing ordinals as `2nd` rather than `second`."""
    ambiguity: float
    """Multiplier on leaving out what the map makes obvious ("take the second right" for a door)."""
    turns: float
    """Route preference: > 1 likes turning at halls and counting small, < 1 likes counting doors far."""
    ends: float
    """Route preference for `Z` frames ("the last door", "at the end") over numbers."""
    abbrev: float = 0.0
    """Multiplier on the `abbreviations` knob: 0 for most givers, who spell side words out."""
    terse: float = 0.0
    """Multiplier on the `terse` knob: how readily this giver writes "2nd door left"."""

    def typo_for(self, word: str) -> str | None:
        """This giver's misspelling of a keyword, or None when the word is no keyword."""
        for w, t in self.typos:
            if w == word:
                return t
        return None

    def habits(self, family: str, n: int) -> np.ndarray:
        """This giver's fixed preference weights over `n` phrasings of one choice `family`."""
        return _habits(self.seed, self.habit, family, n)


@lru_cache(maxsize=65536)
def _habits(seed: int, habit: float, family: str, n: int) -> np.ndarray:
    rng = np.random.default_rng([seed, zlib.crc32(family.encode()), n])
    w = rng.dirichlet(np.full(n, habit))
    w = 0.85 * w + 0.15 / n  # nobody is completely rigid
    w.setflags(write=False)
    return w


def make_givers(n: int, seed: int) -> tuple[Style, ...]:
    """`n` givers with styles drawn from `seed`; ids `g01`, `g02`, ... (deterministic)."""
    rng = np.random.default_rng([seed, 0x61E5])
    givers: list[Style] = []
    width = max(2, len(str(n)))
    for i in range(n):
        typos = tuple((word, str(options[int(rng.integers(len(options)))])) for word, options in KEYWORD_TYPOS.items())
        careless = rng.random() < 0.3
        givers.append(
            Style(
                id=f"g{i + 1:0{width}d}",
                seed=int(rng.integers(2**31)),
                weight=float(rng.lognormal(0.0, 0.45)),
                habit=float(rng.choice([0.15, 0.3, 0.6, 1.2])),
                verbosity=float(rng.lognormal(0.0, 0.5)),
                chatty=float(rng.lognormal(0.0, 0.6)),
                typo_rate=float(rng.beta(1.2, 40.0) * (3.0 if careless else 1.0)),
                typos=typos,
                punctuation=float(rng.beta(2.0, 3.5) if careless else rng.beta(8.0, 1.5)),
                lowercase=bool(careless and rng.random() < 0.6),
                texting=float(rng.beta(1.0, 3.0)) if careless and rng.random() < 0.5 else 0.0,
                digits=float(rng.beta(0.7, 2.5)),
                ambiguity=float(rng.lognormal(0.0, 0.6)),
                turns=float(rng.lognormal(0.0, 0.5)),
                ends=float(rng.lognormal(0.0, 0.5)),
                abbrev=float(rng.lognormal(0.5, 0.5)) if rng.random() < 0.3 else 0.0,
                terse=float(rng.lognormal(0.5, 0.7)) if rng.random() < 0.35 else 0.0,
            )
        )
    return tuple(givers)
