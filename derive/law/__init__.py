"""Stage 1, the law: a TOML law file read and checked, never executed (docs/laws.md).
``format`` (the file, ``load_law``), ``grammar`` (the whitelisting expression parser),
``symbols`` (the reserved names), ``dimensions``, ``relations``, ``names`` (every name and
free text that may reach generated code) and ``commands`` (what a law that is not shipped
is regenerated with). It imports the algebra only. See docs/architecture.md."""
