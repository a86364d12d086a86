"""Arrow schemas of the stored tables, each tagged with its name and schema version.

Every Parquet file Wayframe writes carries two metadata keys, `wayframe.schema` (the table name
below) and `wayframe.schema_version`; readers refuse a file whose version is missing or unknown, so a
later layout change can never be misread silently.
"""

from __future__ import annotations

import pyarrow as pa

SCHEMA_KEY = b"wayframe.schema"
VERSION_KEY = b"wayframe.schema_version"
SCHEMA_VERSION = "1"
KNOWN_VERSIONS: frozenset[str] = frozenset({SCHEMA_VERSION})

SEGMENT = pa.struct(
    [
        pa.field("start", pa.int32(), nullable=False),
        pa.field("end", pa.int32(), nullable=False),
        pa.field("frame", pa.string(), nullable=False),
    ]
)
"""One segment: tokens `start .. end-1` describe `frame` (e.g. "EDL2")."""

INSTRUCTIONS = pa.schema(
    [
        pa.field("id", pa.string(), nullable=False),
        pa.field("text", pa.string(), nullable=False),
        pa.field("tokens", pa.list_(pa.string()), nullable=False),
        pa.field("token_starts", pa.list_(pa.int32()), nullable=False),
        pa.field("token_ends", pa.list_(pa.int32()), nullable=False),
        pa.field("giver", pa.string(), nullable=False),
        pa.field("route", pa.string(), nullable=False),
        pa.field("map_id", pa.string(), nullable=False),
        pa.field("start_node", pa.string(), nullable=False),
        pa.field("start_heading", pa.float64(), nullable=False),
        pa.field("goal", pa.string(), nullable=True),  # null: raw text still awaiting a goal
        pa.field("area", pa.string(), nullable=False),
    ]
)

ANNOTATIONS = pa.schema(
    [
        pa.field("instruction_id", pa.string(), nullable=False),
        pa.field("annotator", pa.string(), nullable=False),
        pa.field("segments", pa.list_(SEGMENT), nullable=False),
        pa.field("created", pa.timestamp("ms", tz="UTC"), nullable=False),
        pa.field("gold", pa.bool_(), nullable=False),
        pa.field("status", pa.string(), nullable=False),
        pa.field("note", pa.string(), nullable=False),
    ]
)

MAP_NODES = pa.schema(
    [
        pa.field("map_id", pa.string(), nullable=False),
        pa.field("id", pa.string(), nullable=False),
        pa.field("kind", pa.string(), nullable=False),
        pa.field("x", pa.float64(), nullable=False),
        pa.field("y", pa.float64(), nullable=False),
        pa.field("label", pa.string(), nullable=False),
        pa.field("area", pa.string(), nullable=False),
    ]
)

MAP_EDGES = pa.schema(
    [
        pa.field("map_id", pa.string(), nullable=False),
        pa.field("source", pa.string(), nullable=False),
        pa.field("target", pa.string(), nullable=False),
        pa.field("kind", pa.string(), nullable=False),
    ]
)

TABLES: dict[str, pa.Schema] = {
    "instructions": INSTRUCTIONS,
    "annotations": ANNOTATIONS,
    "map_nodes": MAP_NODES,
    "map_edges": MAP_EDGES,
}
"""Table name (the `wayframe.schema` metadata value) -> its Arrow schema."""

STATUSES: tuple[str, ...] = ("done", "flagged", "skipped", "suggested")
"""Annotation statuses in use; others are allowed (any non-empty word) so the UI can add more."""


def schema_for(name: str) -> pa.Schema:
    """The named schema with its version metadata attached, ready for writing."""
    try:
        schema = TABLES[name]
    except KeyError:
        raise KeyError(f"unknown table {name!r}; known: {', '.join(TABLES)}") from None
    return schema.with_metadata({SCHEMA_KEY: name.encode(), VERSION_KEY: SCHEMA_VERSION.encode()})


def table_name_of(schema: pa.Schema) -> str | None:
    """The `wayframe.schema` metadata value of a stored schema, or None if absent."""
    meta = schema.metadata or {}
    value = meta.get(SCHEMA_KEY)
    return value.decode("utf-8", "replace") if value is not None else None


def version_of(schema: pa.Schema) -> str | None:
    """The `wayframe.schema_version` metadata value of a stored schema, or None if absent."""
    meta = schema.metadata or {}
    value = meta.get(VERSION_KEY)
    return value.decode("utf-8", "replace") if value is not None else None
