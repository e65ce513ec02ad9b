"""Reference numbers computed independently (../shared/reference, copied to tests/reference)."""

import os

# One BLAS thread per process: the tests run beside other processes on 2 cores, where a threaded dense
# LU was measured 12x slower (set before NumPy loads its BLAS).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import json  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# CI runs the property tests on a fixed set of examples (reproducible); elsewhere they explore.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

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
