"""docs/claims.md and docs/laws.md stay true: every claim example is the shipped law's own
claim, every kind has one, and the limits the law format documents are the parser's."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import derive
from derive.law import grammar as expr
from derive.law.format import CLAIM_KINDS, LAWS_DIR

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _toml_blocks(text: str) -> list[dict]:
    return [tomllib.loads(b) for b in re.findall(r"```toml\n(.*?)```", text, re.S)]


def test_claim_examples_are_the_shipped_claims_one_per_kind():
    shipped = {}
    for name in derive.shipped_laws():
        for c in tomllib.loads((LAWS_DIR / f"{name}.toml").read_text()).get("claims", []):
            shipped.setdefault(c["id"], []).append(c)
    kinds = set()
    examples = [c for b in _toml_blocks((DOCS / "claims.md").read_text())[1:] for c in b["claims"]]
    for c in examples:
        assert c in shipped.get(c["id"], []), c["id"]
        kinds.add(c["kind"])
    assert kinds == set(CLAIM_KINDS)


def test_law_docs_state_the_parser_limits():
    text = (DOCS / "laws.md").read_text()
    assert f"at most **{expr.MAX_NODES} syntax nodes**" in text
    assert f"{expr.MAX_DEPTH} levels deep" in text and f"{expr.MAX_LENGTH} characters" in text
    assert f"at most {expr.MAX_POWER}" in text


def test_readme_links_both():
    readme = (DOCS.parent / "README.md").read_text()
    assert "docs/laws.md" in readme and "docs/claims.md" in readme
