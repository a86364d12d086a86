"""The kinds of map nodes and edges (SPEC §2): plain names, importable without pyarrow (the map
code needs them; the Arrow table schemas in `schema.tables` re-export them)."""

from __future__ import annotations

NODE_KINDS: tuple[str, ...] = ("junction", "end", "door", "room")
"""Map node kinds (SPEC §2), in the order messages list them."""
EDGE_KINDS: tuple[str, ...] = ("hall", "doorway")
"""Map edge kinds (SPEC §2)."""
