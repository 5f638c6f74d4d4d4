"""Stage 2, the mechanics: from a law to its equations of motion (docs/architecture.md).
``equations`` (kinetic energy, the Poincare equations on SE(2), the knife-edge reduction,
actuators), ``model`` (``derive``: the dimensional and dimensionless forms, the physical
region) and ``notes`` (what in a law is probably a mistake: an unused parameter, a period
that is not the smallest)."""
