"""Generated numeric code of the sleigh laws (by `sleigh generate`; never edited by hand).

registry.py lists the laws; each law folder holds one numpy and one CasADi module per
form. This package imports numpy, casadi and math only."""
