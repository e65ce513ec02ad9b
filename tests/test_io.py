import os

import pytest

from tendril._io import atomic_path, write_text_atomic


def test_atomic_write_mode_and_content(tmp_path):
    old = os.umask(0o022)
    try:
        p = write_text_atomic(tmp_path / "sub" / "a.txt", "hello")
    finally:
        os.umask(old)
    assert p.read_text() == "hello"
    assert (os.stat(p).st_mode & 0o777) == 0o644  # an ordinary file: 0666 less the umask


def test_nothing_left_half_written(tmp_path):
    target = tmp_path / "b.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("partial")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["b.txt"]
