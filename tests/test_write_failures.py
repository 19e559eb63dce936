"""Write failures: a full disk, a read-only folder, a file-size limit, a file appearing meanwhile.

Each must end with one line on stderr naming the path and the cause, exit
status 2, no partial file and no temporary left, and nothing the user had
changed. The full and read-only folders are tmpfs mounts (the suite runs as
root on a Linux machine; where mounting is not allowed those tests say so and
skip); the file-size limit is RLIMIT_FSIZE set in the child when it starts
writing its outputs, with SIGXFSZ ignored so that write() returns EFBIG
instead of killing the process.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from polyshade.cli.main import main
import polyshade.files as files
from polyshade.files import OutputError, publish

# 128 x 128: the --raw array is 196,736 bytes, the 8-bit PNG a few kB
SCENE = ('[image]\nwidth = 128\nheight = 128\n[camera]\neye = [0.0, 0.0, 3.0]\n[[light]]\ntype = "directional"\n'
         '[[object]]\nprimitive = "icosphere"\nsubdivisions = 1\n')


def cli(cwd, *args):
    # --quiet: a render that takes over 2 s (shaders compiled cold) would add a progress line
    args = (*args, "--quiet") if args[:1] == ("render",) else args
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300, env=dict(os.environ, POLYSHADE_VALIDATION="1"))


def one_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if not line.startswith("polyshade: note:")]
    assert len(lines) == 1 and lines[0].startswith("polyshade: "), stderr
    return lines[0]


def listing(folder: Path) -> dict:
    """Every file in ``folder`` (hidden ones too: temporaries start with a dot) and its content's hash."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}


@pytest.fixture
def mount(tmp_path):
    """mount(options) -> a fresh tmpfs folder, unmounted afterwards."""
    made = []

    def make(options: str) -> Path:
        d = tmp_path / f"mnt{len(made)}"
        d.mkdir()
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(d)], capture_output=True, text=True)
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()}); this check needs root on Linux")
        made.append(d)
        return d

    yield make
    for d in reversed(made):
        subprocess.run(["umount", str(d)], capture_output=True)


def test_full_disk_leaves_nothing(tmp_path, mount):
    (tmp_path / "s.toml").write_text(SCENE)
    d = mount("size=64k")
    (d / "old.txt").write_text("the user's file\n")
    before = listing(d)
    # the PNG fits, the raw array (192 kB) does not: neither may be left
    proc = cli(tmp_path, "render", "s.toml", "-o", str(d / "a.png"), "--raw", str(d / "a.npy"))
    assert proc.returncode == 2, proc.stderr
    line = one_line(proc.stderr)
    assert str(d / "a.npy") in line and "No space left on device" in line
    assert listing(d) == before


def test_read_only_folder(tmp_path, mount):
    (tmp_path / "s.toml").write_text(SCENE)
    d = mount("size=1m")
    (d / "keep.png").write_text("the user's picture\n")
    r = subprocess.run(["mount", "-o", "remount,ro", str(d)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    before = listing(d)
    for target in ("new.png", "keep.png"):  # a new file, and an existing one with --force
        proc = cli(tmp_path, "render", "s.toml", "-o", str(d / target), "--force")
        assert proc.returncode == 2, proc.stderr
        line = one_line(proc.stderr)
        assert str(d / target) in line and "Read-only file system" in line
        assert listing(d) == before


# The real command, with a file size limit of 100 kB from the moment it starts writing its outputs.
# Not from the start: Mesa 25's lavapipe (Debian 13) backs device memory with memory files, which
# the limit stops growing too, and the driver then dies of SIGBUS before anything is written.
LIMITED_RENDER = """
import resource, signal, sys
import polyshade.cli.render as render_cli
from polyshade.cli.main import main
real = render_cli.publish_all
def limited(*args, **kw):
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() fails with EFBIG instead of the signal killing us
    resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))
    return real(*args, **kw)
render_cli.publish_all = limited
sys.exit(main(sys.argv[1:]))
"""


def test_file_size_limit(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.run([sys.executable, "-c", LIMITED_RENDER, "render", "s.toml", "-o", "out/a.png", "--raw",
                           "out/a.npy", "--quiet"], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                          env=dict(os.environ, POLYSHADE_VALIDATION="1"))
    assert proc.returncode == 2, proc.stderr
    line = one_line(proc.stderr)
    assert "out/a.npy" in line and "file too large" in line
    assert listing(out) == {}


def test_file_appearing_while_rendering_is_kept(tmp_path, monkeypatch, capsys):
    """Another program creates -o after the early check: the render must not replace it."""
    (tmp_path / "s.toml").write_text(SCENE)
    monkeypatch.chdir(tmp_path)
    import polyshade.cli.render as render_cli

    real = render_cli.publish_all

    def late(items, **kw):  # runs after the render, before the names are taken
        Path("a.png").write_text("written by someone else\n")
        return real(items, **kw)

    monkeypatch.setattr(render_cli, "publish_all", late)
    assert main(["render", "s.toml", "-o", "a.png", "--raw", "a.npy"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "a.png" in line and "file exists" in line
    assert Path("a.png").read_text() == "written by someone else\n"
    assert sorted(listing(tmp_path)) == ["a.png", "s.toml"]  # no a.npy, no temporary


def test_two_commands_one_output(tmp_path):
    """Two CLIs given the same -o at once: exactly one writes it, the other exits 2 and changes nothing."""
    (tmp_path / "s.toml").write_text(SCENE)
    procs = [subprocess.Popen([sys.executable, "-m", "polyshade", "render", "s.toml", "-o", "a.png", "--width", str(w)],
                              cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for w in (120, 121)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(rc for rc, _ in results)
    assert codes == [0, 2], results
    loser = next(err for rc, err in results if rc == 2)
    assert "a.png" in one_line(loser) and "file exists" in loser
    from PIL import Image

    winner = [120, 121][[rc for rc, _ in results].index(0)]
    assert Image.open(tmp_path / "a.png").size == (winner, 128)
    assert sorted(listing(tmp_path)) == ["a.png", "s.toml"]


# -- publish itself ------------------------------------------------------------------


def test_publish_all_puts_back_what_it_replaced(tmp_path, monkeypatch):
    """A failure while taking the second name undoes the first, including a file --force replaced."""
    (tmp_path / "a.txt").write_text("old a\n")
    (tmp_path / "b").mkdir()  # b cannot be written: it is a folder
    with pytest.raises(OutputError, match="is a directory"):
        files.publish_all([(tmp_path / "a.txt", "new a\n", ""), (tmp_path / "b", "new b\n", "")], force=True)
    assert (tmp_path / "a.txt").read_text() == "old a\n"

    # the second name appears between the temporaries and the names: the first is undone too
    real_stage = files._stage

    def stage_then_race(target, *a):
        tmp = real_stage(target, *a)
        if target.name == "d.txt":
            target.write_text("someone else's d\n")
        return tmp

    monkeypatch.setattr(files, "_stage", stage_then_race)
    with pytest.raises(OutputError, match="appeared while polyshade worked"):
        files.publish_all([(tmp_path / "c.txt", "c\n", ""), (tmp_path / "d.txt", "d\n", "")])
    assert not (tmp_path / "c.txt").exists() and (tmp_path / "d.txt").read_text() == "someone else's d\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b", "d.txt"]


def test_publish_refuses_devices_and_folders(tmp_path):
    with pytest.raises(OutputError, match="not a regular file"):
        publish("/dev/full", b"x", force=True)
    with pytest.raises(OutputError, match="is a directory"):
        publish(tmp_path, b"x", force=True)
    with pytest.raises(OutputError, match="does not exist"):
        publish(tmp_path / "no" / "x.png", b"x")


def test_threads_racing_for_one_name(tmp_path):
    """Eight threads publish the same new name: one wins, seven get OutputExists, the file is whole."""
    wins, losses = [], []

    def go(i):
        try:
            publish(tmp_path / "x.bin", bytes([i]) * 100_000)
            wins.append(i)
        except OutputError:
            losses.append(i)

    threads = [threading.Thread(target=go, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(wins) == 1 and len(losses) == 7
    assert (tmp_path / "x.bin").read_bytes() == bytes([wins[0]]) * 100_000
    assert [p.name for p in tmp_path.iterdir()] == ["x.bin"]


# -- the promises of the command line ---------------------------------------------------


def test_raw_without_force_keeps_the_file(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    (tmp_path / "keep.npy").write_bytes(b"the user's array")
    for raw in ("keep.npy", "keep"):  # "keep" would have become keep.npy
        proc = cli(tmp_path, "render", "s.toml", "-o", "a.png", "--raw", raw)
        assert proc.returncode == 2, proc.stderr
        assert raw in one_line(proc.stderr)
    assert (tmp_path / "keep.npy").read_bytes() == b"the user's array"
    assert not (tmp_path / "a.png").exists()


def test_raw_to_a_device_is_refused():
    proc = cli("/tmp", "render", "--raw", "/dev/full", "--force", "-o", "/dev/null")
    assert proc.returncode == 2
    one_line(proc.stderr)
    assert not os.path.exists("/dev/full.npy")


def test_output_naming_a_folder(tmp_path):
    (tmp_path / "d").mkdir()
    for args in (["-o", "d"], ["-o", "d", "--force"]):
        proc = cli(tmp_path, "render", *args)
        assert proc.returncode == 2
        assert "is a directory" in one_line(proc.stderr)


def test_stability_output_is_not_overwritten(tmp_path):
    (tmp_path / "mine.md").write_text("my notes\n")
    proc = cli(tmp_path, "stability", "--case", "zero_area", "--size", "8", "--output", "mine.md", "--quiet")
    assert proc.returncode == 2
    assert "mine.md" in one_line(proc.stderr) and "file exists" in proc.stderr
    assert (tmp_path / "mine.md").read_text() == "my notes\n"
    proc = cli(tmp_path, "stability", "--case", "zero_area", "--size", "8", "--output", "mine.md", "--quiet",
               "--force")
    assert proc.returncode in (0, 1), proc.stderr
    assert (tmp_path / "mine.md").read_text().startswith("# Numerical stability")
