"""The benchmark scripts' report helpers: polyshade.science.report, and the repository root."""

from pathlib import Path

from polyshade.science.report import machine, markdown_table, write_section  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent
