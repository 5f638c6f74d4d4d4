"""Generated numeric code of the sleigh laws (by `sleigh generate`; never edited by hand).

registry.py lists the laws; each law folder holds, per form, a numpy and a CasADi
module of the dynamics and a numpy and a CasADi module of the claim functions, the
REPORT.md and the stored search result. This package imports numpy, casadi and math
only."""
