"""Reading the ``[[claims]]`` of a law: keys, types and values, checked before anything is
derived. The format is documented in :mod:`derive.verify.decide`.

Every error is one line naming the file, the claim (its index and id) and the key.
"""

from __future__ import annotations

from dataclasses import dataclass

from derive.errors import LawError
from derive.law.format import Law
from derive.law.names import path_text

EXPECTED = ("proved", "refuted", "not_checkable")
COMMON = {"id", "kind", "form", "expected", "paper", "note", "when", "define", "symbols",
          "assume", "paper_error"}
KEYS = {
    "first_integral": {"expr"},
    "invariant_relation": {"expr"},
    "invariant_measure": {"expr", "singular", "fixed_points"},
    "lyapunov": {"expr", "derivative", "regions", "cases", "grows_on"},
    "involution": {"map"},
    "average": {"expr", "closed_form"},
    "equation": {"lhs", "rhs", "flow_derivative_of", "solution", "over", "on", "compare",
                 "regions", "examples"},
    "growth_law": {"exponent", "prefactor", "region", "mean_speed", "numeric"},
}
REQUIRED = {
    "first_integral": ("expr",), "invariant_relation": ("expr",),
    "invariant_measure": ("expr",), "lyapunov": ("expr",), "involution": ("map",),
    "average": ("expr", "closed_form"), "equation": (), "growth_law": ("exponent",),
}
COMPARE = ("identical", "positive_multiple", "gradient")
OVER = ("state", "velocities")
REGION_KEYS = {"state", "params", "sign", "split"}
SIGN_WORDS = ("positive", "negative", "nonnegative", "nonpositive", "zero", "indefinite")


@dataclass(frozen=True)
class Claim:
    """One claim of a law file, with its raw data (checked for keys and types)."""
    index: int
    id: str
    kind: str
    form: str
    expected: str
    paper: str
    note: str
    data: dict
    where: str                  # "path: [[claims]][i] (id)"

    def at(self, key: str) -> str:
        """Where a key of this claim is, for error messages."""
        return f"{self.where} {key}"

    def get(self, key, default=None):
        return self.data.get(key, default)

    def strings(self, key) -> list[str]:
        """A key that holds one string or a list of strings, as a list."""
        v = self.data.get(key)
        if v is None:
            return []
        return [v] if isinstance(v, str) else list(v)


def read_claims(law: Law) -> list[Claim]:
    """The claims of ``law``, each checked for known keys and the type of every value."""
    out = []
    for i, raw in enumerate(law.claims):
        cid = raw.get("id", "")
        where = f"{path_text(law.path)}: [[claims]][{i}] ({cid})"
        kind = raw.get("kind")
        allowed = COMMON | KEYS.get(kind, set())
        unknown = sorted(set(raw) - allowed)
        if unknown:
            raise LawError(f"{where}: unknown key(s) {', '.join(unknown)} for kind {kind!r} "
                           f"(allowed: {', '.join(sorted(allowed))})")
        for key in REQUIRED.get(kind, ()):
            if key not in raw:
                raise LawError(f"{where}: missing key {key!r} (required for kind {kind!r})")
        form = raw.get("form", "dimensionless")
        expected = raw.get("expected", "proved")
        if expected not in EXPECTED:
            raise LawError(f"{where} expected: expected one of {', '.join(EXPECTED)}, "
                           f"got {expected!r}")
        for key in ("paper", "note"):
            if key in raw and not isinstance(raw[key], str):
                raise LawError(f"{where} {key}: expected a string, got {type(raw[key]).__name__}")
        if "paper_error" in raw and not isinstance(raw["paper_error"], bool):
            raise LawError(f"{where} paper_error: expected true or false")
        c = Claim(i, cid, kind, form, expected, raw.get("paper", ""), raw.get("note", ""),
                  dict(raw), where)
        _check_types(c)
        _check_form_names(c, law)
        out.append(c)
    return out


def _err(c: Claim, key: str, what: str) -> LawError:
    return LawError(f"{c.at(key)}: {what}")


def _expr_like(v) -> bool:
    return isinstance(v, str) or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _str_or_list(c: Claim, key: str) -> None:
    v = c.data.get(key)
    if v is None:
        return
    if isinstance(v, str):
        return
    if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
        raise _err(c, key, "expected a string or a non-empty list of strings")


def _table(c: Claim, key: str, *, values=_expr_like, what="expressions") -> None:
    v = c.data.get(key)
    if v is None:
        return
    if not isinstance(v, dict) or not v:
        raise _err(c, key, f"expected an inline table {{ NAME = ... }} of {what}")
    for name, x in v.items():
        if not values(x):
            raise _err(c, f"{key}.{name}", f"expected {what[:-1]}, got {x!r}")


def _check_types(c: Claim) -> None:
    d = c.data
    for key in ("expr", "closed_form", "derivative", "on", "exponent", "prefactor",
                "region", "mean_speed"):
        if key in d and not _expr_like(d[key]):
            raise _err(c, key, f"expected an expression string, got {d[key]!r}")
    for key in ("lhs", "rhs", "flow_derivative_of", "assume", "singular"):
        _str_or_list(c, key)
    _table(c, "when")
    _table(c, "define", values=lambda x: isinstance(x, str), what="expression strings")
    _table(c, "symbols", values=lambda x: isinstance(x, (int, float)) and not isinstance(x, bool),
           what="numbers (a value for numeric checks)")
    _table(c, "map", values=lambda x: isinstance(x, str), what="expression strings")
    _table(c, "numeric", values=lambda x: isinstance(x, (int, float)) and not isinstance(x, bool),
           what="numbers (the parameters and initial state of the numeric check)")
    _table(c, "solution", values=lambda x: isinstance(x, str), what="expression strings")
    if "fixed_points" in d and not isinstance(d["fixed_points"], bool):
        raise _err(c, "fixed_points", "expected true or false")
    if "over" in d and d["over"] not in OVER:
        raise _err(c, "over", f"expected one of {', '.join(OVER)}, got {d['over']!r}")
    if "compare" in d and d["compare"] not in COMPARE:
        raise _err(c, "compare", f"expected one of {', '.join(COMPARE)}, got {d['compare']!r}")
    if c.kind == "equation":
        sources = [k for k in ("lhs", "flow_derivative_of", "solution") if k in d]
        if len(sources) != 1:
            raise _err(c, "lhs", "an equation needs exactly one of lhs, flow_derivative_of "
                       "or solution")
        if "solution" in d:
            if "rhs" in d:
                raise _err(c, "rhs", "a solution claim takes no rhs (the system is the rhs)")
        elif "rhs" not in d:
            if "regions" not in d:
                raise _err(c, "rhs", "missing key 'rhs' (or give regions for a sign claim)")
        else:
            n_l = len(c.strings(sources[0]))
            if n_l != len(c.strings("rhs")):
                raise _err(c, "rhs", f"expected {n_l} right-hand side(s), one per "
                           f"{sources[0]}, got {len(c.strings('rhs'))}")
    if "regions" in d:
        regs = _tables(c, d["regions"], "regions", "{ state = ..., params = ..., sign = ... }")
        for i, r in enumerate(regs):
            key = f"regions[{i}]"
            unknown = sorted(set(r) - REGION_KEYS)
            if unknown:
                raise _err(c, key, f"unknown key(s) {', '.join(unknown)} "
                           f"(allowed: {', '.join(sorted(REGION_KEYS))})")
            if r.get("sign") not in SIGN_WORDS:
                raise _err(c, f"{key}.sign", f"expected one of {', '.join(SIGN_WORDS)}, "
                           f"got {r.get('sign')!r}")
            for k in ("state", "params"):
                v = r.get(k)
                if v is not None and not (isinstance(v, str) or (
                        isinstance(v, list) and all(isinstance(x, str) for x in v))):
                    raise _err(c, f"{key}.{k}", "expected a relation string or a list of them")
            if "split" in r and not isinstance(r["split"], str):
                raise _err(c, f"{key}.split", "expected a parameter name")
    if "cases" in d:
        cs = d["cases"]
        if not isinstance(cs, dict) or set(cs) - {"parameter", "splits", "expected"} \
                or not isinstance(cs.get("parameter"), str) \
                or not isinstance(cs.get("splits"), list) \
                or not all(isinstance(x, str) for x in cs["splits"]):
            raise _err(c, "cases", "expected { parameter = \"NAME\", splits = [\"Z1 > 0\", ...], "
                       "expected = [{ from = ..., to = ..., \"Z1 > 0\" = SIGN }, ...] }")
        exp = _tables(c, cs.get("expected", []), "cases.expected")
        for i, e in enumerate(exp):
            for k in ("from", "to"):
                if not isinstance(e.get(k), str):
                    raise _err(c, f"cases.expected[{i}].{k}", "expected an expression string "
                               "(\"-oo\" and \"oo\" for no bound)")
            for k, v in e.items():
                if k in ("from", "to"):
                    continue
                if k not in cs["splits"]:
                    raise _err(c, f"cases.expected[{i}]", f"{k!r} is not one of the splits "
                               f"{cs['splits']}")
                if v not in SIGN_WORDS:
                    raise _err(c, f"cases.expected[{i}].{k}", f"expected one of "
                               f"{', '.join(SIGN_WORDS)}, got {v!r}")
    if "grows_on" in d:
        g = d["grows_on"]
        ok = (isinstance(g, dict) and set(g) == {"state", "parameter", "intervals"}
              and isinstance(g["state"], str) and isinstance(g["parameter"], str)
              and isinstance(g["intervals"], list)
              and all(isinstance(x, list) and len(x) == 2 and all(isinstance(y, str) for y in x)
                      for x in g["intervals"]))
        if not ok:
            raise _err(c, "grows_on", "expected { state = \"Z1 > 0\", parameter = \"NAME\", "
                       "intervals = [[\"FROM\", \"TO\"], ...] }")
    if "examples" in d:
        ex = _tables(c, d["examples"], "examples", "{ label = \"...\", NAME = VALUE, ... }")
        for i, e in enumerate(ex):
            for k, v in e.items():
                if k == "label":
                    if not isinstance(v, str):
                        raise _err(c, f"examples[{i}].label", "expected a string")
                elif not (isinstance(v, (int, float)) and not isinstance(v, bool)):
                    raise _err(c, f"examples[{i}].{k}", f"expected a number, got {v!r}")


#: keys whose strings are words, not expressions
_WORD_KEYS = {"id", "kind", "form", "expected", "paper", "note", "label", "sign", "over",
              "compare", "symbols", "define"}
#: keys of a claim whose inline tables are keyed by names of the form
_NAME_TABLES = {"when", "map", "solution", "numeric"}
_DIMENSIONAL_ONLY = ("t", "P", "M", "dP", "dM", "m", "c1", "c2", "I", "k", "T", "c1_t",
                     "c1_tt", "c2_t", "c2_tt", "I_t", "I_tt", "k_t", "k_tt")


def _names_in(value, key: str):
    """(key, name) for every name used in the expression strings of a claim's value, the
    names keying its ``when``, ``map``, ``solution`` and ``examples`` tables and the names
    given as ``parameter`` or ``split``."""
    import ast

    if isinstance(value, dict):
        named = key in _NAME_TABLES or key.startswith("examples[")
        for k, v in value.items():
            if k in _WORD_KEYS:
                continue
            sub = f"{key}.{k}" if key else k
            if named:
                yield sub, k
            if k in ("parameter", "split") and isinstance(v, str):
                yield sub, v
            else:
                yield from _names_in(v, sub)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _names_in(v, f"{key}[{i}]")
    elif isinstance(value, str):
        try:
            tree = ast.parse(value.strip(), mode="eval")
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            return        # the verifier names the syntax error
        called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
        for n in ast.walk(tree):
            if isinstance(n, ast.Name) and id(n) not in called:
                yield key, n.id


def _check_form_names(c: Claim, law: Law) -> None:
    """A claim in a form the law lacks, or a claim using a name of the other form, is
    refused naming the claim and the key, with the fix (``form = "dimensional"``, or the
    claim's ``symbols``)."""
    dl = law.dimensionless
    if c.form == "dimensionless" and dl is None:
        raise _err(c, "form", "the law has no [dimensionless] table and a claim is "
                   "dimensionless by default; add form = \"dimensional\" to this claim")
    if dl is None:
        return
    local = set(c.data.get("symbols") or {}) | set(c.data.get("define") or {})
    state = [str(s) for s, _ in (*dl.state, *dl.position)]
    dimless = {str(dl.time[0]), *state, *(f"d{s}" for s in state),
               *(str(s) for s, _ in dl.parameters)}
    dimensional = {p.name for p in law.parameters} | set(_DIMENSIONAL_ONLY)
    if dl.position:
        dimensional |= {"x", "y", "dx", "dy"}
    dimensional -= dimless
    for key, name in _names_in(c.data, ""):
        if name in local:
            continue
        if c.form == "dimensionless" and name in dimensional:
            raise _err(c, key, f"{name!r} is a name of the dimensional form, not of the "
                       "dimensionless one (this claim's form, the default); add form = "
                       f"\"dimensional\" to this claim, or use the dimensionless names "
                       f"(time {dl.time[0]}; state {', '.join(state)}; parameters "
                       f"{', '.join(str(s) for s, _ in dl.parameters)})")
        if c.form == "dimensional" and name in dimless:
            raise _err(c, key, f"{name!r} is a name of the dimensionless form, not of the "
                       "dimensional one; remove form = \"dimensional\" from this claim, or "
                       "write it in the law's parameters and variables")


def _tables(c, value, key: str, shape: str = ""):
    """``value`` when it is a list of inline tables, else one error naming ``key``."""
    if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
        raise _err(c, key, "expected a list of inline tables" + (f" {shape}" if shape else ""))
    return value


__all__ = ["Claim", "EXPECTED", "read_claims"]
