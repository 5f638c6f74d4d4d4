"""Stage 6, code: ``modules`` (the numpy and CasADi modules of a form), ``claims`` (the
functions of the proved claims), ``printers`` (expressions to code), ``codecheck`` (every
emitted module parsed and checked before it is written) and ``folder`` (a generated folder
written all at once). derive.pipeline runs the stages in order. See docs/architecture.md."""
