"""The annotation guidelines shown on the help screen: what each frame means, with an example.

Plain data (no Textual) so the text can be checked on its own and reused in the README.
"""

from __future__ import annotations

from wayframe.schema.frames import VALID_FRAMES, Frame

EXAMPLES: dict[str, str] = {
    "GHL1": "take the first left",
    "GHL2": "turn into the second hallway on your left",
    "GHL3": "go past two halls and take the third left",
    "GHLZ": "take the last left before the end",
    "GHR1": "turn right at the first hallway",
    "GHR2": "take the second right",
    "GHR3": "the third hall on the right",
    "GHRZ": "the last hallway on your right",
    "GHSZ": "walk to the end of the hall",
    "EDL1": "enter the first door on the left",
    "EDL2": "it is the second door on your left",
    "EDL3": "go in the third door to the left",
    "EDLZ": "the last door on the left",
    "EDR1": "enter the first door on the right",
    "EDR2": "go through the second door on your right",
    "EDR3": "the third room on the right",
    "EDRZ": "the last room on the right",
    "EDSZ": "the door straight ahead at the end of the hall",
}

RULES: tuple[str, ...] = (
    "A segment covers the words that describe one action, e.g. 'take the second door on your left'.",
    "Words that describe no action (greetings, landmarks only, 'you will see', the goal itself) stay outside every segment.",
    "G (go to a side hall) goes with H only; E (enter a door) with D only; S (straight ahead) with Z only.",
    "Ordinals count in walking order from where the previous action ended; Z is the last one / the one at the end.",
    "Keep typos as the giver wrote them; flag (F) an instruction that cannot be followed on the map, with a note.",
    "Accept only when the map's verdict says the route reaches the goal; otherwise fix it or flag it.",
)


def frame_rows() -> list[tuple[str, str, str]]:
    """(frame, meaning, example) for every valid frame, in `VALID_FRAMES` order."""
    return [(str(f), f.describe(), EXAMPLES[str(f)]) for f in VALID_FRAMES]


def describe(frame: Frame | None) -> str:
    return "no frame yet" if frame is None else frame.describe()
