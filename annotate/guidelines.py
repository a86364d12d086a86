"""The annotation guidelines shown on the help screen: the rules of docs/guidelines.md in brief, and
what each frame means, with an example.

Plain data (no Textual) so the text can be checked on its own (against docs/guidelines.md) and reused.
"""

from __future__ import annotations

from wayframe.schema.frames import VALID_FRAMES, Frame

EXAMPLES: dict[str, str] = {
    "GHL1": "turn left down the hallway",
    "GHL2": "take the second left",
    "GHL3": "go past two halls and take the third left",
    "GHLZ": "at the end of the hall turn left",
    "GHR1": "take a right",
    "GHR2": "your second right into the hallway",
    "GHR3": "the third hall on the right",
    "GHRZ": "walk to the end and turn right",
    "GHSZ": "go to the end of the hall",
    "EDL1": "turn left through the doorway",
    "EDL2": "enter the second door on the left",
    "EDL3": "go in the third door to the left",
    "EDLZ": "the last door on the left",
    "EDR1": "turn right into the bedroom",
    "EDR2": "walk into the second door on your right",
    "EDR3": "the third room on the right",
    "EDRZ": "the door on the far right",
    "EDSZ": "go straight through the doorway at the end of the hall",
}
"""One example per frame, from the table in docs/guidelines.md §3 where it has one."""

RULES: tuple[str, ...] = (
    "One segment = one action. It runs from the first word of the clause that starts the action (a leading "
    "'then', 'and', 'next' included) to the last word that says which action it is: its verb, side, ordinal "
    "or entity. Filler, landmarks, commas and periods in between stay inside. (docs/guidelines.md §1)",
    "An advance belongs to the action it leads into: '[Walk down the hallway. Turn left into the open doorway|EDL1]'. "
    "'turn right and go down the hall' is one segment, the turn's. (§1)",
    "Outside every segment: greetings and sign-offs; leaving the start room ('Exit the room and turn left.', "
    "'once out, turn right', an opening 'Turn around'); stop and wait clauses ('and stop', 'wait there', "
    "'stop in the doorway'); landmarks before or between actions. A segment never starts with stop, wait or stand. (§2)",
    "The goal description stays outside: no room number is ever inside a segment "
    "('[enter the second door on the left|EDL2], room 422'), nor 'that's your room'. (§2)",
    "Door or hall? A door (E..D) when the turn leads into a door, doorway, room or entrance "
    "('hang a right through the 2nd doorway' = EDR2); otherwise a hall (G..H). (§3)",
    "Ordinal: none said = 1; 'next', 'closest' = 1; 'last', 'far', 'farthest', 'at the end' = Z. Relative counting counts "
    "what the text passes on that side: 'not this hall, the next' = 2. A 4th or later cannot be a frame. (§3)",
    "Side words inside landmark clauses are not a side ('with the windows to your right'). Corrections: the corrected "
    "action is the segment, retracted words inside: '[turn left, sorry, right|GHR1]'. Terse text keeps its words: "
    "'[2nd door left|EDL2]'. (§3)",
    "Keep typos as the giver wrote them; flag (F) an instruction that cannot be followed on the map, with a note.",
    "Accept only when the map's verdict says the route reaches the goal; otherwise fix it or flag it.",
)
"""The rules of docs/guidelines.md in brief (section numbers refer to it); the UI's help shows them."""


def frame_rows() -> list[tuple[str, str, str]]:
    """(frame, meaning, example) for every valid frame, in `VALID_FRAMES` order."""
    return [(str(f), f.describe(), EXAMPLES[str(f)]) for f in VALID_FRAMES]


def describe(frame: Frame | None) -> str:
    return "no frame yet" if frame is None else frame.describe()
