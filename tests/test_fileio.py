"""Reading scripts and writing files atomically: byte-order marks, symlinks, failures, messages."""

import os

import pytest

import charli
from charli.errors import CharliFileError
from charli.fileio import atomic_path, read_text, write_atomic


def listing(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_byte_order_mark_is_read_kept_by_the_writer_and_not_counted_as_a_column(tmp_path):
    f = tmp_path / "bom.charli"
    f.write_bytes(b"\xef\xbb\xbfcube(1);\nnosuch(2);\n")
    with pytest.raises(charli.CharliError) as info:
        charli.load(f)
    assert (info.value.line, info.value.column) == (2, 1)
    f.write_bytes(b"\xef\xbb\xbfcube( 1 );\n")
    k = charli.load(f)
    assert k.to_script() == "\ufeffcube(1);\n"
    assert charli.loads(k.to_script()).to_script() == "\ufeffcube(1);\n"   # kept through a round trip
    assert read_text(f) == "\ufeffcube( 1 );\n"


def test_a_write_replaces_a_symlinks_target_and_keeps_the_link(tmp_path):
    target = tmp_path / "real.txt"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "link.txt"
    link.symlink_to(target.name)
    write_atomic(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert os.stat(target).st_mode & 0o777 == 0o640
    assert listing(tmp_path) == ["link.txt", "real.txt"]


@pytest.mark.parametrize("failure", [OSError(28, "No space left on device"), KeyboardInterrupt(),
                                     MemoryError(), RuntimeError("a bug in a writer")])
def test_the_temporary_file_is_removed_on_any_failure(tmp_path, failure):
    (tmp_path / "out.glb").write_bytes(b"previous")
    with pytest.raises((CharliFileError, type(failure))):
        with atomic_path(tmp_path / "out.glb") as tmp:
            with open(tmp, "wb") as f:
                f.write(b"half")
            raise failure
    assert listing(tmp_path) == ["out.glb"]
    assert (tmp_path / "out.glb").read_bytes() == b"previous"


def test_a_failed_rename_removes_the_temporary_file_and_names_the_path_once(tmp_path):
    (tmp_path / "folder").mkdir()
    with pytest.raises(CharliFileError) as info:
        write_atomic(tmp_path / "folder", "text")   # a folder cannot be replaced by a file
    assert listing(tmp_path) == ["folder"]
    assert info.value.format().count(str(tmp_path / "folder")) == 1


def test_text_utf8_cannot_hold_is_refused_with_its_line_and_column_and_nothing_is_written(tmp_path):
    f = tmp_path / "s.charli"
    f.write_text("before")
    with pytest.raises(CharliFileError) as info:
        write_atomic(f, "cube(1);\ncube(\udc80);\n")
    assert info.value.message == ("cannot write: the character U+DC80 at line 2, column 6 (a lone surrogate) "
                                  "cannot be written as UTF-8")
    assert f.read_text() == "before" and listing(tmp_path) == ["s.charli"]


def test_read_errors_name_the_path_once(tmp_path):
    for path, reason in ((tmp_path / "nope.charli", "No such file or directory"), (tmp_path, "it is a folder")):
        with pytest.raises(CharliFileError) as info:
            read_text(path)
        assert info.value.format() == f"{path}: error: cannot read: {reason}"
