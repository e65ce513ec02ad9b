"""The ahead-of-time compiled kernels (issue 10, start-up; tendril.numerics.kernels._aot): the guard
that keeps a call of other argument types away from the exported code, the name that changes with
the code, and a fresh process that solves from a built module without importing numba, with the
same numbers as numba's compilation of the same kernels."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tendril as t
from tendril.numerics.kernels import _aot

SRC = Path(t.__file__).resolve().parent.parent

#: the signature of ``shoot``'s first seven arguments, as the builder writes it
SPEC = [["array", "float64", 2, "C", True], ["float64"], ["int64"], ["array", "float64", 1, "C", False],
        ["array", "float64", 2, "A", True], ["bool"], ["array", "float64", 1, "F", True]]


def _args():
    return [np.zeros((3, 3)), 1.0, 2, np.zeros(4), np.zeros((4, 6))[:, ::2], True, np.zeros(5)]


def _guard():
    return _aot.guarded("k", [(lambda *a: "exported", SPEC)], lambda name: (lambda *a: f"numba {name}"))


def test_the_guard_passes_exactly_the_signature_to_the_exported_kernel():
    g = _guard()
    assert g(*_args()) == "exported"
    ok = _args()
    ok[1], ok[2], ok[5] = np.float64(1.0), np.int64(2), np.bool_(False)
    ok[0].setflags(write=False)  # read-only where the kernel only reads
    assert g(*ok) == "exported"


@pytest.mark.parametrize("i, bad", [
    (0, np.zeros((3, 3), np.float32)),   # another dtype (the exported code would read garbage)
    (0, [[0.0] * 3] * 3),                # not an array (it would crash the process)
    (0, np.zeros(3)),                    # another rank
    (0, np.zeros((3, 3), order="F")),    # not C-contiguous where the kernel assumes it
    (0, np.zeros((3, 3)).view(np.matrix)),  # a subclass
    (1, 1),                              # an int where a float64 was compiled for
    (2, 2.0),
    (2, True),                           # bool is not int64
    (3, np.zeros(8)[::2]),               # strided where C-contiguous was compiled for
    (5, 1),
    (6, np.zeros(5).astype(">f8")),      # byte-swapped
])
def test_the_guard_hands_any_other_call_to_numba(i, bad):
    a = _args()
    a[i] = bad
    assert _guard()(*a) == "numba k"


def test_the_guard_hands_read_only_arrays_and_wrong_counts_to_numba():
    a = _args()
    a[3].setflags(write=False)  # the kernel writes into this one
    assert _guard()(*a) == "numba k"
    assert _guard()(*_args()[:-1]) == "numba k"
    unaligned = np.frombuffer(bytes(8 * 5 + 1), dtype=np.uint8)[1:].view(np.float64)
    a = _args()
    a[6] = unaligned
    assert not unaligned.flags.aligned and _guard()(*a) == "numba k"


def test_a_kernel_exported_for_two_signatures_serves_both():
    # as gauss_shoot_clamped, called with writable and with read-only nodes
    writes = [["array", "float64", 2, "C", False], *SPEC[1:]]  # the kernel may write into its first argument
    g = _aot.guarded("k", [(lambda *a: "first", writes), (lambda *a: "second", SPEC)],
                     lambda name: (lambda *a: "numba"))
    a = _args()
    assert g(*a) == "first"
    a[0].setflags(write=False)
    assert g(*a) == "second"
    a[1] = np.float32(1.0)
    assert g(*a) == "numba"


def test_the_module_name_follows_the_kernel_sources(tmp_path, monkeypatch):
    sources = [tmp_path / "a.py", tmp_path / "b.py"]
    for p in sources:
        p.write_text("x = 1\n")
    monkeypatch.setattr(_aot, "_sources", lambda: sources)
    first = _aot.module_name()
    assert first == _aot.module_name() and first.startswith(_aot.PREFIX)
    sources[1].write_text("x = 2\n")
    assert _aot.module_name() != first


CHILD = """
import json, sys
import tendril as t
p = t.solve_perversion(t.Rod(), mu=-0.1, method="shooting")
out = {"T": p.tension, "kappa": p.max_curvature, "Y": p._Y.tolist()}
out["numba"] = "numba" in sys.modules
if sys.argv[1] == "float32":  # a call the module was not built for: numba compiles it, no crash
    import numpy as np
    from tendril.numerics import kernels as k
    J = np.zeros((6, 6), np.float32)
    k.jac_dev(np.zeros(6, np.float32), np.zeros(6, np.float32), np.array([1.0, 1, 0.75, 0], np.float32), J)
    out["J41"] = float(J[4, 0])
    out["numba_after"] = "numba" in sys.modules
print(json.dumps(out))
"""


def _child(cache: Path, mode: str = "") -> tuple[dict, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "TENDRIL_AOT"))}
    env |= {"NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(SRC)}
    r = subprocess.run([sys.executable, "-c", CHILD, mode], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1]), r.stderr


#: a module of older kernel code for this interpreter, and one for another Python
STALE, OTHER_PYTHON = _aot.PREFIX + "0" * 16, _aot.PREFIX + "0" * 16 + ".cpython-399-x86_64-linux-gnu.so"


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    cache = tmp_path_factory.mktemp("cache")
    (cache / "tendril_aot").mkdir()
    for stale in (STALE + _aot._suffix(), STALE + ".json", OTHER_PYTHON):
        (cache / "tendril_aot" / stale).write_text("an older build")
    try:
        _aot.build(lambda: t.solve_perversion(t.Rod(), mu=-0.1, method="shooting").max_curvature,
                   where=cache / "tendril_aot")
    except RuntimeError as e:  # no C compiler on this machine
        pytest.skip(f"no ahead-of-time build here: {e}")
    return cache


def test_a_fresh_process_solves_from_the_built_module_without_numba(built):
    out, err = _child(built)
    assert not out["numba"] and err == ""
    ref = t.solve_perversion(t.Rod(), mu=-0.1, method="shooting")  # numba's compilation, this process
    assert out["T"] == ref.tension and out["kappa"] == ref.max_curvature
    assert np.array_equal(np.array(out["Y"]), ref._Y)
    assert math.isclose(out["T"], t.asymptotic_helix(t.Rod(), mu=-0.1).tension, rel_tol=1e-15)


def test_a_build_removes_older_modules_of_this_python_only(built):
    names = {p.name for p in (built / "tendril_aot").iterdir()}
    assert OTHER_PYTHON in names and not {STALE + _aot._suffix(), STALE + ".json"} & names
    assert {_aot.module_name() + _aot._suffix(), _aot.module_name() + ".json"} <= names


def test_a_call_the_module_was_not_built_for_goes_to_numba(built):
    out, _ = _child(built, "float32")
    assert not out["numba"] and out["numba_after"]
    assert out["J41"] == -1.0  # d kappa2'/d F1 = -1/Lambda at X = 0, eq. (27)


def test_a_damaged_module_is_reported_once_and_numba_serves(tmp_path, monkeypatch, capsys):
    from tendril.numerics.kernels import _jit

    where = tmp_path / "tendril_aot"
    where.mkdir()
    name = _aot.module_name()
    (where / (name + _aot._suffix())).write_bytes(b"not a shared object")
    (where / (name + ".json")).write_text(json.dumps({"exports": {"shoot": [["shoot", SPEC]]}}))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(_jit, "_NOTED", set())
    assert _aot.load(lambda name: None) == {} and _aot.load(lambda name: None) == {}
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "could not be loaded" in err and "tendril compile" in err


def test_the_environment_switch_turns_the_module_off(built, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(built))
    assert _aot.load(lambda name: None)  # found
    monkeypatch.setenv("TENDRIL_AOT", "0")
    assert _aot.load(lambda name: None) == {}


def test_tendril_compile_says_what_failed_and_that_the_cache_is_filled(monkeypatch, capsys):
    import argparse

    from tendril._cli import compile as command
    from tendril.numerics import compiled

    def no_compiler(workload, where=None):
        raise RuntimeError("the ahead-of-time compilation failed (CompileError: gcc not found)")

    monkeypatch.setattr(compiled, "build_ahead_of_time", no_compiler)
    assert command.run(argparse.Namespace(no_aot=False)) == 1
    err = capsys.readouterr().err
    assert "not built" in err and "gcc not found" in err and "--no-aot" in err


def test_the_module_lives_where_the_numba_cache_does(tmp_path, monkeypatch):
    # NUMBA_CACHE_DIR first; else beside the kernels when that is writable (a checkout, an editable
    # install); else the user's cache folder (a read-only site-packages); the read-only folder beside
    # the kernels is still looked in (a system installation's pre-built module)
    if os.name != "posix" or sys.platform == "darwin":
        pytest.skip("the XDG rule is for Linux and the other Unixes")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "given"))
    assert _aot.cache_dir() == tmp_path / "given" / "tendril_aot"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setattr(_aot, "_in_tree", lambda: tmp_path / "site" / "__pycache__")
    (tmp_path / "site").mkdir()
    assert _aot.cache_dir() == tmp_path / "site" / "__pycache__"
    writable = _aot._writable
    monkeypatch.setattr(_aot, "_writable", lambda d: "site" not in d.parts and writable(d))  # read-only
    assert _aot.cache_dir() == tmp_path / "xdg" / "tendril" / "numba"


READ_ONLY_CHILD = """
import json, sys
import tendril as t
assert t.__file__.startswith(sys.argv[2]), t.__file__
if sys.argv[1] == "build":  # what tendril compile does, for one solve
    from tendril.numerics.compiled import build_ahead_of_time
    built = build_ahead_of_time(lambda: t.solve_perversion(t.Rod(), mu=-0.1, method="shooting").max_curvature)
    print(json.dumps({"path": str(built.path)}))
else:
    p = t.solve_perversion(t.Rod(), mu=-0.1, method="shooting")
    print(json.dumps({"numba": "numba" in sys.modules, "T": p.tension, "kappa": p.max_curvature}))
"""


def test_a_read_only_installation_builds_and_loads_the_module_in_the_user_cache_folder(tmp_path):
    import shutil
    import stat

    from _permissions import obeys_permissions

    prefix = obeys_permissions()
    if prefix is None:
        pytest.skip("cannot run a child that obeys file permissions here (root without setpriv)")
    tmp_path.chmod(0o755)
    site = tmp_path / "site"
    shutil.copytree(Path(t.__file__).resolve().parent, site / "tendril", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "child.py").write_text(READ_ONLY_CHILD)
    xdg = tmp_path / "xdg"
    xdg.mkdir()
    paths = [site, *site.rglob("*")]
    for p in paths:  # read-only, as a system site-packages
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "TENDRIL_AOT"))}
    env |= {"PYTHONPATH": str(site), "HOME": "/nonexistent", "XDG_CACHE_HOME": str(xdg),
            "PYTHONDONTWRITEBYTECODE": "1"}
    try:
        runs = [subprocess.run([*prefix, sys.executable, str(tmp_path / "child.py"), mode, str(site / "tendril")],
                               capture_output=True, text=True, env=env, timeout=600) for mode in ("build", "solve")]
    finally:
        for p in paths:
            p.chmod(p.stat().st_mode | stat.S_IWUSR)
    for r in runs:
        assert r.returncode == 0, r.stderr
    built, solved = (json.loads(r.stdout.strip().splitlines()[-1]) for r in runs)
    assert Path(built["path"]).parent == xdg / "tendril" / "numba"
    assert not any((site / "tendril").rglob(_aot.PREFIX + "*"))  # nothing beside the read-only sources
    ref = t.solve_perversion(t.Rod(), mu=-0.1, method="shooting")
    assert not solved["numba"] and solved["T"] == ref.tension and solved["kappa"] == ref.max_curvature


CHAIN_CHILD = """
import json, sys
from tendril import Rod
from tendril.finite import ClampedRod, solve_clamped
p = ClampedRod(Rod(), turns=3)
sol = solve_clamped(p, z=0.6 * p.L)
for k in range(1, 5):  # Newton's method, then the Taylor series of the fine and the coarse mesh
    sol = solve_clamped(p, z=(0.6 - 0.01 * k) * p.L, guess=sol)
print(json.dumps({"numba": "numba" in sys.modules, "series": sol.tangent.series.uses}))
"""


def test_the_built_module_serves_a_chain_of_clamped_neighbours_without_numba():
    """What `tendril compile` trains on covers the neighbour solves from a Taylor series: a fresh
    process runs a chain of them from the module alone."""
    if _aot.built_module() is None:
        pytest.skip("tendril compile has not built the module for this code here")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "TENDRIL_AOT"))}
    r = subprocess.run([sys.executable, "-c", CHAIN_CHILD], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["series"] >= 2 and not out["numba"], (out, r.stderr)
