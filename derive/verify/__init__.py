"""Stage 3, the claims of a law file decided exactly (docs/claims.md): ``claims`` (reading
them; ``claims_format`` is the format's reference), ``context`` (one claim's frame,
definitions, assumptions and admissible points), the checkers ``flow`` (first integrals,
relations, measures), ``lyapunov``, ``maps`` (involutions, averages) and ``equation``, and
``decide`` (``verify``, ``verify_law``: a verdict for every claim, within a budget)."""
