"""Design-time tuning: the gain search (``ehbfta tune``), its space, objectives and the
model file it writes."""

OBJECTIVES = ("claims", "tracking", "causal")
"""What ``ehbfta tune`` can minimise (see :mod:`.objectives`)."""

STRATEGY_NAMES = ("finite_time", "star", "saturated")
"""The strategies of :data:`ehbfta.derivation.derive.STRATEGIES` (a test keeps them equal),
named here so that the command line needs no sympy to list them."""
