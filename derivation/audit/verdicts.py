"""What one audit item says: the paper's claim, how it was checked, and the verdict."""

from __future__ import annotations

from dataclasses import dataclass, field

VERIFIED = "verified"
CORRECTED = "verified with correction"
REFUTED = "refuted"
NOT_CHECKABLE = "not checkable"
VERDICTS = (VERIFIED, CORRECTED, REFUTED, NOT_CHECKABLE)


@dataclass(frozen=True)
class Item:
    """One step of the proof (or one inequality it relies on), audited."""

    eq: str  # the paper's equation number(s)
    claim: str  # what the paper states
    method: str  # how it was checked
    verdict: str  # one of VERDICTS, computed
    evidence: dict = field(default_factory=dict)  # numbers that back the verdict
    correction: str = ""  # the corrected statement, itself verified

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"unknown verdict {self.verdict!r}")
