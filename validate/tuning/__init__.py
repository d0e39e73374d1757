"""Design-time tuning: the gain search (``ehbfta tune``), its space, objectives and the
model file it writes."""

OBJECTIVES = ("claims", "tracking", "causal", "own", "robust")
"""What ``ehbfta tune`` can minimise (see :mod:`.objectives`)."""

