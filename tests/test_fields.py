"""docs/fields.md is what `configs/fields.py` generates from the code: a field added, a default changed or a
meaning rewritten without regenerating it fails here."""

import os

from configs import fields

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_fields_table_is_the_code_s():
    with open(os.path.join(ROOT, "docs", "fields.md")) as f:
        assert f.read() == fields.table(), "docs/fields.md is stale: python configs/fields.py > docs/fields.md"


def test_every_field_has_a_meaning():
    rows = [line for line in fields.table().splitlines() if line.startswith("| `")]
    assert rows and all(not line.endswith("| - |") for line in rows), [r for r in rows if r.endswith("| - |")]
