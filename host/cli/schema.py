"""``polyshade schema``: the JSON Schema of the scene format, for editors (polyshade.scene.schema)."""

from __future__ import annotations

import json


def add_parser(sub):
    p = sub.add_parser("schema", help="print the JSON Schema of the scene format")
    p.add_argument("--markdown", action="store_true", help="every key as a Markdown table instead")


def run(args) -> int:
    from polyshade.scene.schema import markdown, schema

    print(markdown() if args.markdown else json.dumps(schema(), indent=1))
    return 0
