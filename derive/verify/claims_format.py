"""The format of the ``[[claims]]`` tables of a law file (read by derive.verify.claims, decided by
derive.verify.decide). This docstring is the reference of the format.

Keys of every claim::

    id       = "eq31"            # the paper's label where it has one, else section + name
    kind     = "lyapunov"        # first_integral | invariant_relation | invariant_measure |
                                 # lyapunov | involution | average | equation | growth_law
    form     = "dimensionless"   # or "dimensional" (default dimensionless)
    expected = "proved"          # what verification must give: proved | refuted |
                                 # not_checkable (default proved)
    paper    = "eq30 (4.2), eq31 (4.3)"   # the paper's label text, for the report
    note     = "..."             # why, for the report (e.g. why a claim is refuted)
    paper_error = true           # the paper prints this and it is wrong (the report lists
                                 # these as discrepancies; other refuted claims are checks
                                 # that a condition is necessary)
    when     = { delta = "0" }   # a specialisation of parameters
    symbols  = { k_plus = 1.5 }  # extra constants of the claim, with a value for numerics
    define   = { B = "sqrt(mu*(1 - mu)/J)" }   # local names, defined in order
    assume   = ["delta > 0", "J > 0", "0 < mu < 1", "k_plus > 1"]   # on parameters

Names in expressions: the form's state, time and parameters (for the dimensional form the
law's parameters, fixed values included), the configuration variables (``phi x y`` or
``phi X Y``), the claim's ``symbols`` and ``define`` names, and the derived quantities:

    dZ1 dZ2 (dP dM), dphi dX dY (dx dy)   right-hand sides of the system
    v1 omega                             the platform velocities in the state
    div                                  the divergence of the reduced system
    region1 region2 ...                  the physical conditions (each > 0)
    m c1 c2 I k, c1_t c1_tt c2_t c2_tt I_t k_t k_tt, T   (dimensional form) the functions
                                         of time eq001 (1.4), their derivatives, and the
                                         kinetic energy on the constraint

With ``over = "velocities"`` (equations only) ``v1 v2 omega`` are free velocities and
``P M T`` the momenta and kinetic energy as functions of them (eq02 (1.6)).

Keys of each kind:

* ``first_integral``: ``expr`` F; proved when dF/dt = F_t + grad F . f vanishes
  identically.
* ``invariant_relation``: ``expr`` F; proved when dF/dt vanishes on F = 0 (F is solved for
  a variable it is linear in).
* ``invariant_measure``: ``expr`` the density rho; proved when d rho/dt + div(rho f) = 0.
  The singular set (factors of the denominator) is analysed: invariant or not, filled
  with fixed points or not; ``singular = ["Z2"]`` and ``fixed_points = true`` state what
  the paper says about it.
* ``lyapunov``: ``expr`` F; its derivative along the flow, factored; ``derivative`` a
  printed derivative compared with it; ``regions = [{ state = "Z1 > 0", params =
  "alpha < 0", sign = "positive", split = "alpha" }]`` the sign of the derivative on
  regions (for all time; ``split`` names a parameter along which the engine may
  subdivide); ``cases = { parameter = "alpha", splits = ["Z1 > 0", "Z1 < 0"], expected =
  [{ from = "-oo", to = "0", "Z1 > 0" = "positive", "Z1 < 0" = "negative" }, ...] }`` the
  intervals of one parameter on which the sign is definite, computed without being told
  and compared with the list; ``grows_on = { state = "Z1 > 0", parameter = "alpha",
  intervals = [["-oo", "0"], ...] }`` the union of the intervals where the derivative is
  positive on that half-plane.
* ``involution``: ``map = { Z1 = "-Z1", tau = "-tau", delta = "-delta" }`` a map of state,
  time (t -> +-t + c) and parameters; proved when it carries solutions to solutions.
* ``average``: ``expr`` and ``closed_form``: the mean over one period (state variables held
  fixed) computed in closed form (derive.algebra.averages) and compared.
* ``equation``: a printed equation. ``lhs`` (an expression in the derived quantities) or
  ``flow_derivative_of`` (F: the left-hand side is dF/dt along the flow), and ``rhs`` the
  printed right-hand side; lists for several equations. ``solution = { Z1 = "...", Z2 =
  "C0" }`` instead checks a printed solution. ``on = "omega"`` restricts to a relation;
  ``compare`` is ``identical`` (default), ``positive_multiple`` (under ``assume``) or
  ``gradient`` (equal up to terms free of the velocities). ``regions`` states the sign of
  the first left-hand side; ``examples = [{ label = "fig42a", alpha = -0.5, ... }]``
  evaluates the first left-hand side at parameter values for the report.

* ``growth_law``: the law of acceleration from large speed, from the large-speed
  expansion (derive.asymptotics, docs/asymptotics.md): ``exponent`` k of |x| ~ C tau**k
  ("1/3"; "1" for linear growth), ``prefactor`` C (the slope <g> for linear growth),
  ``region = "EXPR > 0"`` a relation that holds exactly where the averaged coefficient c
  is positive (proved when c/EXPR is positive under ``assume``), ``mean_speed`` the
  leading-order mean of the limit cycle with drag, and ``numeric = { alpha = 2, ..., Z1 =
  30, Z2 = 0, periods = 400 }`` the parameters, initial state and length of the run of
  ``sleigh verify --numeric`` (derive.verify.growth, sleigh.analysis.crosscheck).

A claim whose printed formula disagrees with the derivation is refuted with both forms
and a numeric check at a random point in the detail; a claim is never loosened to pass.
"""
