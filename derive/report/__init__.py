"""Stage 5, what a reader sees: ``markdown`` (REPORT.md of a law) and ``present`` (the
readable text and LaTeX of derived expressions, as ``sleigh derive`` prints them)."""
