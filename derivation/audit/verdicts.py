"""What one audit step says, what it rests on, and how a verdict travels down the proof.

Every step of the proof is an :class:`Item` with the steps it rests on
(``premises``).  Its own check gives it a verdict; :func:`resolve` then makes
the verdicts of the whole graph consistent by one rule: a step whose check passed but
which rests on a refuted step (directly or through others) is "rests on a refuted
step", with the chain down to the refuted one; one that rests on a step that cannot be
checked here (an external lemma) is "conditional", naming those steps.  No step keeps
a verdict its premises do not support.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

VERIFIED = "verified"
CORRECTED = "verified with correction"
REFUTED = "refuted"
NOT_CHECKABLE = "not checkable"
RESTS = "rests on a refuted step"
CONDITIONAL = "conditional"  # verified, given premises that are not checkable here
VERDICTS = (VERIFIED, CORRECTED, CONDITIONAL, REFUTED, NOT_CHECKABLE, RESTS)

# how general a check is (every item says which)
PROVED = "proved for all admissible parameters"
EXACT = "exact identity, all parameters (sympy)"
WITNESS = "refuted for all admissible parameters (explicit witness)"
COUNTEREXAMPLE = "counterexample, re-checked exactly"
SAMPLED = "sampled, not proved"
AT_VALUES = "exact at the model's values (rationals)"
EXTERNAL = "rests on an external result"


@dataclass(frozen=True)
class Item:
    """One step of the proof (or one inequality it relies on), audited."""

    id: str  # short key the graph uses
    eq: str  # the paper's equation number(s)
    claim: str  # what the paper states
    method: str  # how it was checked
    verdict: str  # one of VERDICTS; computed
    evidence: dict = field(default_factory=dict)  # what the check returned
    correction: str = ""  # the corrected statement, itself checked
    premises: tuple[str, ...] = ()  # ids of the steps it rests on
    basis: str = PROVED  # how general the check is
    readings: tuple[tuple[str, str], ...] = ()  # (reading of the extracted text, verdict)
    chain: tuple[str, ...] = ()  # set by resolve(): down to the refuted step, or the
    # not-checkable steps a conditional one rests on

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"unknown verdict {self.verdict!r}")


def resolve(items: list[Item]) -> list[Item]:
    """Propagate refutations, then conditions, down the premises (in the items' order,
    which is topological; see the module docstring)."""
    done: dict[str, Item] = {}
    out = []
    for item in items:
        missing = [p for p in item.premises if p not in done]
        if missing:
            raise ValueError(f"{item.id}: premises {missing} are not audited before it")
        bad = next((done[p] for p in item.premises if done[p].verdict in (REFUTED, RESTS)),
                   None)
        if bad is not None and item.verdict not in (REFUTED,):
            item = replace(item, verdict=RESTS, chain=(bad.id, *bad.chain))
        elif item.verdict in (VERIFIED, CORRECTED):
            open_ = [q for p in item.premises for q in
                     ((p,) if done[p].verdict == NOT_CHECKABLE else
                      done[p].chain if done[p].verdict == CONDITIONAL else ())]
            if open_:
                item = replace(item, verdict=CONDITIONAL, chain=tuple(dict.fromkeys(open_)))
        done[item.id] = item
        out.append(item)
    return out
