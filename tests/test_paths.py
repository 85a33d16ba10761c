"""crowdplan.paths: every output path is checked before work starts, and the check creates nothing."""

import os
import tempfile

import pytest

from crowdplan.errors import CrowdplanError
from crowdplan.paths import FIGURE_SUFFIXES, OutputPathError, check_output_dir, check_output_file


def test_a_writable_file_and_a_missing_parent_pass_without_creating_anything(tmp_path):
    assert check_output_file(tmp_path / "a.csv") == tmp_path / "a.csv"
    assert check_output_file(tmp_path / "new" / "deeper" / "a.csv", "--csv file")
    assert check_output_dir(tmp_path / "new" / "run")
    assert list(tmp_path.iterdir()) == []  # no stub folders or probe files left behind


def test_an_existing_file_may_be_replaced_and_is_left_untouched(tmp_path):
    path = tmp_path / "a.csv"
    path.write_text("old")
    check_output_file(path)
    assert path.read_text() == "old"


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda d: d, "is a folder; give a file name"),
        (lambda d: (d / "f").write_text("x") and d / "f" / "out.png", "'f' is a file, not a folder"),
        (lambda d: (d / "f").write_text("x") and d / "f" / "a" / "b" / "out.png", "is a file, not a folder"),
        (lambda d: d / "out.xyz", "has '.xyz'; use one of .png, .pdf, .svg"),
        (lambda d: d / "out", "has no extension; use one of .png"),
    ],
)
def test_bad_file_paths_give_one_line(tmp_path, make, fragment):
    target = make(tmp_path)
    with pytest.raises(OutputPathError) as err:
        check_output_file(target, "--out figure", FIGURE_SUFFIXES)
    assert fragment.replace("'f'", repr(str(tmp_path / "f"))) in str(err.value) or fragment in str(err.value)
    assert "\n" not in str(err.value) and isinstance(err.value, CrowdplanError)


def test_a_file_where_a_folder_is_expected(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputPathError, match="is a file, not a folder"):
        check_output_dir(tmp_path / "f")
    with pytest.raises(OutputPathError, match="is a file, not a folder"):
        check_output_dir(tmp_path / "f" / "sub")


def test_an_empty_path(tmp_path):
    with pytest.raises(OutputPathError, match="the path is empty"):
        check_output_file("")
    with pytest.raises(OutputPathError, match="the path is empty"):
        check_output_dir(" ")


def test_an_unwritable_folder_is_found_by_a_real_probe(tmp_path, monkeypatch):
    # Root may write anywhere (chmod does not stop it), so the probe itself is made to fail as a read-only mount does.
    def read_only(*_a, **_k):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    with pytest.raises(OutputPathError, match="is not writable \\(Read-only file system\\)"):
        check_output_file(tmp_path / "new" / "a.csv")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root ignores permission bits")
def test_a_read_only_folder_and_file(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "kept.csv").write_text("x")
    (ro / "kept.csv").chmod(0o444)
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputPathError, match="not writable"):
            check_output_file(ro / "a.csv")
        with pytest.raises(OutputPathError, match="Permission denied"):
            check_output_file(ro / "kept.csv")
    finally:
        ro.chmod(0o755)
