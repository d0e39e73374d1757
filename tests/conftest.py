"""Shared fixtures: the paper model and its derivation, built once per session."""

from __future__ import annotations

import pytest

from ehbfta.derivation.derive import Derivation, derive
from ehbfta.derivation.model import Model, load_model


@pytest.fixture(scope="session")
def paper_model() -> Model:
    return load_model()


@pytest.fixture(scope="session")
def deriv(paper_model: Model) -> Derivation:
    return derive(paper_model)
