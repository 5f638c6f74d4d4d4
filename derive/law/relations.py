"""Relations of a law file or a claim (``"0 < mu < 1"``), each side parsed by the
whitelisting parser (derive.law.grammar) into derive.algebra.signs.Relation."""

from __future__ import annotations

import ast

from derive.algebra.signs import _OPS, Relation
from derive.errors import LawError
from derive.law.grammar import parse_expr


def parse_relations(text, scope, *, where: str) -> list[Relation]:
    """``"Z1 > 0"``, ``"0 < mu < 1"`` (a chain gives several relations) or a list of such
    strings, each side parsed by the whitelisting parser."""
    if isinstance(text, list):
        out = []
        for i, item in enumerate(text):
            out += parse_relations(item, scope, where=f"{where}[{i}]")
        return out
    if not isinstance(text, str):
        raise LawError(f"{where}: expected a relation such as \"Z1 > 0\", got {text!r}")
    src = text.strip()
    try:
        node = ast.parse(src, mode="eval").body
    except SyntaxError:
        raise LawError(f"{where}: not a valid relation: {text!r}") from None
    if not isinstance(node, ast.Compare) or any(type(o) not in _OPS for o in node.ops):
        raise LawError(f"{where}: expected a relation with <, >, <= or >=, got {text!r}")
    parts = [node.left, *node.comparators]
    exprs = [parse_expr(ast.get_source_segment(src, p), scope, where=where) for p in parts]
    return [Relation(a, _OPS[type(op)], b)
            for a, op, b in zip(exprs, node.ops, exprs[1:], strict=False)]
