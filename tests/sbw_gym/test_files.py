from __future__ import annotations

import os
import stat

import pytest

from sbw_gym.files import atomic_folder, atomic_path, write_text_atomic


def test_an_interrupted_write_leaves_the_old_file_whole(tmp_path):
    target = tmp_path / "results.json"
    write_text_atomic(target, "old")
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as temporary:
        temporary.write_text("half")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["results.json"]  # no temporary left behind


def test_written_files_get_the_permissions_of_a_plain_open(tmp_path):
    previous = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "sub" / "report.md", "text")
    finally:
        os.umask(previous)
    mode = stat.S_IMODE((tmp_path / "sub" / "report.md").stat().st_mode)
    assert mode == 0o644


def test_a_folder_is_replaced_whole_and_an_interrupted_one_leaves_the_old_folder(tmp_path):
    target = tmp_path / "model"
    with atomic_folder(target) as build:
        (build / "a.txt").write_text("old")
        (build / "stale.txt").write_text("old")
    with atomic_folder(target) as build:
        (build / "a.txt").write_text("new")
    assert sorted(os.listdir(target)) == ["a.txt"] and (target / "a.txt").read_text() == "new"
    with pytest.raises(KeyboardInterrupt), atomic_folder(target) as build:
        (build / "a.txt").write_text("half")
        raise KeyboardInterrupt
    assert (target / "a.txt").read_text() == "new"
    assert os.listdir(tmp_path) == ["model"]  # no staging folder left behind
