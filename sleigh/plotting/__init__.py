"""The plotting layer: the paper's figure catalogue (:mod:`sleigh.plotting.figures`) and the
plots of the analyses (:mod:`sleigh.plotting.analyses`). The only part of sleigh that
imports matplotlib, and only when a plot is drawn (:func:`sleigh.plotting.base.pyplot`).
See docs/architecture.md."""
