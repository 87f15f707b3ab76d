"""Rewrite the README's scene-format table from the schema (`playground validate --schema`);
tests/test_schema.py fails while the two differ."""
from pathlib import Path

from playground.cli import schema_markdown

README = Path(__file__).resolve().parent.parent / "README.md"
START, END = "<!-- scene-schema:start -->\n", "\n<!-- scene-schema:end -->"
text = README.read_text()
head, rest = text.split(START)
README.write_text(head + START + schema_markdown() + END + rest.split(END, 1)[1])
print(f"wrote the scene schema into {README}")
