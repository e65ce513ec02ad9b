"""Reference numbers computed independently (../shared/reference, copied to tests/reference)."""

import json
from pathlib import Path

import pytest

_HERE = Path(__file__).resolve().parent
_PLACES = (_HERE.parents[1] / "shared" / "reference", _HERE / "reference")


def load_reference(name: str) -> dict:
    for base in _PLACES:
        p = base / f"{name}.json"
        if p.exists():
            return json.loads(p.read_text())
    pytest.fail(f"reference file {name}.json not found in {', '.join(map(str, _PLACES))}")


@pytest.fixture(scope="session")
def statics_ref() -> dict:
    return load_reference("statics")


@pytest.fixture(scope="session")
def perversion_ref() -> dict:
    return load_reference("perversion")


@pytest.fixture(scope="session")
def normal_form_ref() -> dict:
    return load_reference("normal_form")
