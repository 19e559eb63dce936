"""``polyshade schema``: the JSON Schema of the scene format, for editors (polyshade.scene.schema)."""

from __future__ import annotations

import json


def add_parser(sub):
    sub.add_parser("schema", help="print the JSON Schema of the scene format")


def run(_args) -> int:
    from polyshade.scene.schema import schema

    print(json.dumps(schema(), indent=1))
    return 0
