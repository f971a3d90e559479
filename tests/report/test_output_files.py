"""Output files stay where they belong: slugs, no link followed, a manifest for --force."""

from __future__ import annotations

import errno
import json
import logging
import os
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from stiffmap.distributed import _quiet_dask_logs
from stiffmap.errors import InputError
from stiffmap.report import LOCK_NAME, WriteError, atomic_write, output_folder, write_outputs
from stiffmap.report.figures import plain
from stiffmap.report.files import MANIFEST_NAME, Manifest, slug, write_file
from stiffmap.study import load_study, run_study

from conftest import zigzag_study

TINY = zigzag_study("NAME")
EVIL = "x/../../escaped price $\\frac{a$"  # a path that climbs, and broken mathtext


@pytest.fixture(scope="module")
def tiny_result(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("tiny") / "tiny.toml"
    path.write_text(TINY.replace('"NAME"', json.dumps(EVIL)))
    return run_study(load_study(path))


# ---------------------------------------------------------------------------- slugs
@settings(derandomize=True, max_examples=300, deadline=None)
@given(name=st.text(min_size=1, max_size=400))
def test_any_name_round_trips_to_a_file_inside_the_folder(name: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        _round_trip(Path(tmp), name)


def _round_trip(out: Path, name: str) -> None:
    target = out / f"points-{slug(name)}.csv"
    write_file(target, b"x", inside=out)
    assert target.parent == out and os.path.realpath(target).startswith(str(out) + os.sep)
    assert len(target.name.encode()) <= 255
    assert target.name in os.listdir(out)
    assert (out / target.name).read_bytes() == b"x"
    assert slug(name) == slug(name)  # a function of the name


@pytest.mark.parametrize(
    ("a", "b"), [("a/b", "a_b"), ("..", "__"), ("x", "x\0"), ("é", "_"), (".", "_")]
)
def test_distinct_names_give_distinct_slugs(a: str, b: str) -> None:
    assert slug(a) != slug(b)
    for s in (slug(a), slug(b)):
        assert re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9._-]*", s), s


def test_safe_names_are_their_own_slug() -> None:
    assert slug("paper-small") == "paper-small"
    assert slug("x" * 300) != "x" * 300 and len(slug("x" * 300)) == 80 + 9


def test_a_write_outside_the_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "out").mkdir()
    with pytest.raises(InputError, match="would be written outside"):
        write_file(tmp_path / "out" / ".." / "x.csv", b"x", inside=tmp_path / "out")
    assert not (tmp_path / "x.csv").exists()


# ---------------------------------------------------------------------------- links
def test_a_link_at_the_lock_is_an_error_and_its_target_untouched(tmp_path: Path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK_NAME).symlink_to(victim)
    with pytest.raises(InputError, match=r"\.stiffmap\.lock: is a symbolic link"):
        with output_folder(out, force=True):
            pass
    assert victim.read_text() == "precious"
    (out / LOCK_NAME).unlink()
    (out / LOCK_NAME).symlink_to(tmp_path / "nothing")  # dangling: not created through
    with pytest.raises(InputError, match="is a symbolic link"):
        with output_folder(out, force=True):
            pass
    assert not (tmp_path / "nothing").exists()


def test_a_link_at_an_output_or_at_the_old_temporary_name_is_not_followed(
    tmp_path: Path,
) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").symlink_to(victim)
    with pytest.raises(InputError, match=r"results\.csv: is a symbolic link"):
        atomic_write(out / "results.csv", "new")
    (out / "results.csv").unlink()
    # The temporary name used to be predictable: a link planted there took the data.
    (out / f".results.csv.{os.getpid()}.tmp").symlink_to(victim)
    atomic_write(out / "results.csv", "new")
    assert victim.read_text() == "precious"
    assert (out / "results.csv").read_text() == "new"


def test_writing_to_a_folder_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"is a folder, expected a file name to write$"):
        atomic_write(tmp_path, "x")


def test_files_get_the_usual_permissions(tmp_path: Path) -> None:
    mask = os.umask(0o022)
    try:
        atomic_write(tmp_path / "a.csv", "x")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o644


# ---------------------------------------------------------------------------- folders
def test_a_dangling_or_looping_out_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    with pytest.raises(InputError, match=r"dangling: is a symbolic link to nothing \(dangling\)"):
        with output_folder(tmp_path / "dangling", force=False):
            pass
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    with pytest.raises(InputError, match=r"loop: is a symbolic link in a loop$"):
        with output_folder(tmp_path / "loop", force=False):
            pass


def test_a_stale_temporary_file_does_not_block_the_next_run(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / ".stiffmap-tmp-report.html.k2j4h1xq.tmp").write_bytes(b"\0" * 1024)
    with output_folder(out, force=False):
        pass
    assert sorted(os.listdir(out)) == [LOCK_NAME]


def test_force_removes_only_what_stiffmap_wrote(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with output_folder(out, force=False, command="compensate") as folder:
        for name in ("joints-s1.csv", "compensation-s1.png", "report.html"):
            folder.write(name, b"old run")
    (out / "notes.txt").write_text("mine")
    (out / "joints-s1.csv").write_text("edited by the user")
    with output_folder(out, force=True):
        assert sorted(os.listdir(out)) == sorted(
            [LOCK_NAME, MANIFEST_NAME, "notes.txt", "joints-s1.csv"]
        )
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "joints-s1.csv").read_text() == "edited by the user"


def test_force_refuses_a_users_file_with_an_outputs_name(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "table.md").write_text("mine")
    with pytest.raises(InputError, match=r"table\.md: was not written by stiffmap \(or was"):
        with output_folder(out, force=True):
            pass
    assert (out / "table.md").read_text() == "mine"


def test_force_never_removes_an_input_of_the_run(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with output_folder(out, force=False) as folder:
        folder.write("points-s1.csv", b"x,y,z\n")
    with pytest.raises(InputError, match=r"points-s1\.csv: is an input of this run and has"):
        with output_folder(out, force=True, inputs=[out / "points-s1.csv"]):
            pass
    assert (out / "points-s1.csv").read_bytes() == b"x,y,z\n"


# ---------------------------------------------------------------------------- write_outputs
def test_every_output_lands_inside_out_with_a_slug(tmp_path: Path, tiny_result) -> None:
    out = tmp_path / "out"
    (out / "points-x").mkdir(parents=True)  # what `x/../../escaped` climbed through
    with output_folder(out, force=True) as folder:
        written = write_outputs(tiny_result, folder)
    assert all(p.parent == out for p in written)
    assert {p.name for p in tmp_path.iterdir()} == {"out"}
    names = {p.name for p in written}
    assert f"points-{slug(EVIL)}.csv" in names
    assert set(Manifest(out).files) == names


def test_a_full_disk_says_what_was_and_was_not_written(
    tmp_path: Path, tiny_result, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []
    real = os.fsync

    def fsync(fd: int) -> None:
        calls.append(fd)
        if len(calls) == 5:  # manifest, results.csv, manifest, table.md, manifest: full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    out = tmp_path / "out"
    with output_folder(out, force=False) as folder, pytest.raises(WriteError) as info:
        write_outputs(tiny_result, folder)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{out}/points-")
    assert ": No space left on device; written: results.csv, table.md; not written: points-" in (
        message
    )
    assert message.endswith(", report.html")
    assert info.value.written == ["results.csv", "table.md"]
    assert sorted(os.listdir(out)) == sorted([LOCK_NAME, MANIFEST_NAME, "results.csv", "table.md"])


# ---------------------------------------------------------------------------- mathtext
@pytest.mark.parametrize("name", ["price $\\frac{a$", "$5 and $6", "a $x^2$ b"])
def test_a_name_with_dollars_is_shown_as_it_is(name: str) -> None:
    fig = Figure()
    canvas = FigureCanvasAgg(fig)
    mine = fig.text(0.1, 0.5, plain(name))
    literal = fig.text(0.1, 0.2, name, parse_math=False)  # the independent route
    canvas.draw()  # raises for broken mathtext
    renderer = canvas.get_renderer()
    a, b = mine.get_window_extent(renderer), literal.get_window_extent(renderer)
    assert (a.width, a.height) == pytest.approx((b.width, b.height))


# ---------------------------------------------------------------------------- Dask logs
def test_dask_log_lines_are_muted_while_a_client_is_open(caplog: pytest.LogCaptureFixture) -> None:
    logger = logging.getLogger("distributed.client")
    with caplog.at_level(logging.WARNING, logger="distributed.client"):
        with _quiet_dask_logs():
            logger.error("Failed to reconnect to scheduler after 5.00 seconds, closing client")
        assert caplog.records == []
        logger.error("after the block")
    assert [r.getMessage() for r in caplog.records] == ["after the block"]
