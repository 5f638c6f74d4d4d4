"""The exact algebra every stage decides with (docs/architecture.md): ``zero`` (the one zero
test, its witnesses and the trigonometric normal form), ``radicals`` (square roots and
parameter charts), ``signs`` (signs of expressions under assumptions), ``timegens`` (the
trigonometric generators of the functions of time) and ``averages`` (averages over a
period). It imports no other stage."""
