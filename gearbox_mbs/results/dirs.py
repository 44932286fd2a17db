"""Output folders and files: what the program may replace, and how it replaces it.

Nothing the program did not write is deleted or overwritten. Every folder it creates (a run, a
sweep, a sweep case, a study's figures) carries a marker file `.gearbox-mbs-run` (JSON: program,
kind, version); only a folder with the marker of the same kind, or an empty one, is replaced.
A folder is written as a temporary sibling `.NAME.tmp-PID-XXXX` and put in place by renames:
the old folder is renamed aside to `.NAME.old-PID-XXXX`, the new one into place, then the old
one is deleted, so the old or the new folder is always whole on disk. Leftovers of a killed
write (temp or aside folders whose writer is dead) are removed, or an aside folder is put back
when its replacement never arrived, by `clean_leftovers` at the next run.

Checks raise gearbox_mbs.errors.ConfigError with one line naming the flag and the reason.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import secrets
import shutil
import struct
import tempfile
import time
import zlib
from pathlib import Path

from gearbox_mbs import __version__
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.input_files import file_sha256

MARKER_NAME = ".gearbox-mbs-run"
KINDS = ("run", "sweep", "case", "figures", "campbell", "runup", "bifurcation", "wear_run", "periodic")
PNG_TEXT_KEY = "gearbox-mbs"  # tEXt chunk key that marks a PNG this program wrote
# What a run (or case) and a sweep folder hold when this program wrote them (jobs.run, sweep):
# a folder with anything else in it is not replaced whole, so a file a user added survives.
REPORT_FILES = frozenset({"report.html", "report.html.tmp"})
RUN_FILES = REPORT_FILES | {
    MARKER_NAME,
    "config.toml",
    "result.npz",
    "summary.json",
    "summary.json.tmp",
    "time_signals.png",
    "spectrum.png",
    "bands.png",
    "tsa.png",
    "envelope.png",
}
SWEEP_FILES = REPORT_FILES | {
    MARKER_NAME,
    "sweep.csv",
    "sweep.csv.tmp",
    "sweep.png",
    "sweep.png.tmp",
    "sweep_spectra.png",
    "sweep_spectra.png.tmp",
    "sweep_bands.png",
    "sweep_bands.png.tmp",
    "sweep_manifest.json",
    "sweep_manifest.json.tmp",
}
# The `campbell` and `runup` commands' folders (gearbox_mbs/jobs/campbell.py, runup.py).
CAMPBELL_FILES = REPORT_FILES | {
    MARKER_NAME,
    "config.toml",
    "summary.json",
    "summary.json.tmp",
    "campbell.csv",
    "crossings.csv",
    "critical_speeds.csv",
    "critical_speeds.json",
    "campbell.png",
    "campbell.png.tmp",
}
RUNUP_FILES = RUN_FILES | {
    "waterfall.png",
    "order_spectrum.png",
    "order_map.png",
    "tracked_orders.csv",
    "order_spectrum.csv",
    "resonances.csv",
}
# The `periodic` command's folder (gearbox_mbs/jobs/periodic.py).
PERIODIC_FILES = frozenset(
    {MARKER_NAME, "config.toml", "summary.json", "summary.json.tmp", "periodic.csv", "periodic.png", "report.html"}
)
_KIND_FILES = {"sweep": SWEEP_FILES, "campbell": CAMPBELL_FILES, "runup": RUNUP_FILES, "periodic": PERIODIC_FILES}
# A bifurcation folder (gearbox_mbs.jobs.bifurcation): its tables, figures, manifest and step records.
BIFURCATION_FILE = re.compile(
    r"^(config\.toml|bifurcation\.csv|bifurcation_steps\.csv|bifurcation\.png|summary\.json|bifurcation_manifest\.json"
    r"|report\.html"
    r"|step_(up|down)_\d{4}\.npz|portrait_[0-9A-Za-z.+-]+\.png)(\.tmp)?$"
)
# A wear-run folder (gearbox_mbs.jobs.wear_run): its table, life estimate, figures, report, intervals.
WEAR_RUN_FILE = re.compile(
    r"^(config\.toml|wear_run\.csv|rul\.json|wear_run\.png|wear_map\.png|report\.html|REPORT\.md"
    r"|interval_s\d+_\d{3}\.npz)(\.tmp)?$"
)
_PATTERN_KINDS = {"bifurcation": BIFURCATION_FILE, "wear_run": WEAR_RUN_FILE}
MAX_NAME_BYTES = 200  # a folder name's longest: 255 on common file systems, less `.NAME.tmp-PID-XXXXXXXX`
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<what>tmp|old)-(?P<pid>\d+)-[0-9A-Za-z_]+$")


def write_marker(folder, kind: str) -> None:
    """Write the marker of a program-written folder; `kind` one of KINDS. The folder is open
    (being written): `seal` records its files when it is finished."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: allowed {', '.join(KINDS)}")
    _write_marker_data(folder, {"program": "gearbox-mbs", "kind": kind, "version": __version__, "complete": False})


def _write_marker_data(folder, data: dict) -> None:
    path = Path(folder) / MARKER_NAME
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, sort_keys=True) + "\n")
    os.replace(tmp, path)


def marker_data(folder) -> dict | None:
    """The marker of `folder` as a dict (program, kind, version; `files` {name: sha256} and
    `complete` once sealed), or None when it has no valid marker of this program."""
    try:
        data = json.loads((Path(folder) / MARKER_NAME).read_text())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or data.get("program") != "gearbox-mbs" or data.get("kind") not in KINDS:
        return None
    return data


def marker_kind(folder) -> str | None:
    """The kind in `folder`'s marker, or None when it has no valid marker of this program."""
    data = marker_data(folder)
    return None if data is None else data["kind"]


def _own_files(folder: Path) -> dict:
    """{name: sha256} of the regular files directly in `folder`, the marker and symbolic links aside."""
    out = {}
    for entry in sorted(folder.iterdir()):
        if entry.name != MARKER_NAME and entry.is_file() and not entry.is_symlink():
            digest = file_sha256(entry)
            if digest is not None:
                out[entry.name] = digest
    return out


def seal(folder) -> None:
    """Mark the finished folder `folder` complete, with the SHA-256 of every file the program
    wrote directly in it (its subfolders carry their own markers): from then on a file there
    that was changed, or that appeared, is recognised by its content and never replaced
    (`foreign_entry`). A folder without this program's marker is left alone."""
    folder = Path(folder)
    data = marker_data(folder)
    if data is not None:
        _write_marker_data(folder, {**data, "files": _own_files(folder), "complete": True})


def unseal(folder) -> None:
    """Open the sealed folder `folder` again for a job that continues in place (`--resume`): its
    recorded hashes are dropped, since the job rewrites its tables, until `seal` at its end."""
    data = marker_data(folder)
    if data is not None and (data.get("complete") or data.get("files")):
        _write_marker_data(folder, {**data, "files": {}, "complete": False})


def record_files(folder, names) -> None:
    """After the program rewrote the files `names` of the sealed folder `folder` (a report),
    record their new hashes, so that a later rerun still recognises them."""
    folder = Path(folder)
    data = marker_data(folder)
    if data is None or not data.get("complete"):
        return
    files = dict(data.get("files") or {})
    for name in names:
        digest = file_sha256(folder / name)
        if digest is not None:
            files[name] = digest
    _write_marker_data(folder, {**data, "files": files})


def _kind_allows(kind: str, entry: Path) -> bool:
    """Whether a `kind` folder of this program holds a regular file named like `entry`."""
    if not entry.is_file() or entry.is_symlink():
        return False
    if entry.name == MARKER_NAME or entry.name == MARKER_NAME + ".tmp":
        return True
    if kind in _PATTERN_KINDS:
        return bool(_PATTERN_KINDS[kind].match(entry.name))
    return entry.name in _KIND_FILES.get(kind, RUN_FILES)


def foreign_entry(folder, kind: str) -> str | None:
    """The first entry of `folder` that this program did not write there as a `kind` folder, as
    a path relative to `folder` with the reason in parentheses when it is not the name: a file
    whose name such a folder does not hold (a user's file, say), a file whose content differs
    from the hash the sealed marker recorded (edited since), or a file that appeared in a sealed
    folder; None when there is none. Folders of kind "figures" are written into, never
    replaced whole, and are not inspected."""
    folder = Path(folder)
    if kind == "figures":
        return None
    data = marker_data(folder) or {}
    recorded = data.get("files") if isinstance(data.get("files"), dict) else {}
    sealed = data.get("complete") is True
    for entry in sorted(folder.iterdir()):
        if kind == "sweep" and entry.is_dir() and not entry.is_symlink() and marker_kind(entry) == "case":
            inner = foreign_entry(entry, "case")
            if inner is not None:
                return f"{entry.name}/{inner}"
        elif _LEFTOVER.match(entry.name) and entry.is_dir() and marker_kind(entry) is not None:
            continue  # a killed write's temp folder, cleaned by clean_leftovers
        elif not _kind_allows(kind, entry):
            return entry.name
        elif entry.name in (MARKER_NAME, MARKER_NAME + ".tmp"):
            continue
        elif entry.name in recorded:
            if file_sha256(entry) != recorded[entry.name]:
                return f"{entry.name} (changed since gearbox-mbs wrote it)"
        elif sealed:
            return f"{entry.name} (it appeared after gearbox-mbs finished the folder)"
    return None


def _holds_cwd(p: Path) -> bool:
    here = Path.cwd().resolve()
    there = p.resolve()
    return there == here or there in here.parents


def _writable_ancestor(flag: str, value, p: Path) -> None:
    """Refuse a path whose nearest existing ancestor is a file or not writable."""
    a = p.absolute().parent
    while not a.exists() and a != a.parent:
        a = a.parent
    if not a.is_dir():
        raise ConfigError(f"{flag} {value}: {a} is a file, not a folder; allowed a path under a writable folder")
    if not os.access(a, os.W_OK | os.X_OK):
        raise ConfigError(f"{flag} {value}: folder {a} is not writable; allowed a path under a writable folder")


def check_output_dir(flag: str, path, kind: str) -> str:
    """Check that folder `path` (the value of `flag`) may receive output of `kind` (one of KINDS).

    Returns "new" (does not exist), "empty" (an empty folder) or "ours" (holds this program's
    marker of the same kind and only what such a folder holds, so it may be replaced). Raises
    ConfigError, without touching the disk, for a file, a path under a file, a symbolic link,
    the current folder or one holding it, a folder without the marker or with another kind's,
    one holding anything else (`foreign_entry`), an unwritable parent."""
    p = Path(path)
    _writable_ancestor(flag, path, p)
    if p.is_symlink():
        raise ConfigError(f"{flag} {path}: is a symbolic link; allowed a new folder, an empty one or an earlier {kind}")
    if not p.exists():
        return "new"
    if not p.is_dir():
        raise ConfigError(f"{flag} {path}: is a file; allowed a new folder, an empty one or an earlier {kind}")
    if _holds_cwd(p):
        raise ConfigError(
            f"{flag} {path}: is the current folder or holds it; allowed a new or empty subfolder "
            f"such as {flag} runs/NAME"
        )
    try:
        empty = next(p.iterdir(), None) is None
    except OSError as e:
        raise ConfigError(f"{flag} {path}: folder cannot be read ({e.strerror})") from None
    if empty:
        return "empty"
    found = marker_kind(p)
    if found is None:
        raise ConfigError(
            f"{flag} {path}: holds files gearbox-mbs did not write (no {MARKER_NAME} marker); "
            f"allowed a new folder, an empty one or an earlier {kind}"
        )
    if found != kind:
        raise ConfigError(
            f"{flag} {path}: holds a gearbox-mbs {found}, not a {kind}; allowed a new folder, an empty "
            f"one or an earlier {kind}"
        )
    extra = foreign_entry(p, kind)
    if extra is not None:
        which = "" if extra.endswith(")") else ", which gearbox-mbs did not write"
        raise ConfigError(
            f"{flag} {path}: holds {extra}{which}, so it is not replaced; move that away or choose a new folder"
        )
    return "ours"


def prepare_output_dir(flag: str, path, kind: str) -> str:
    """Remove the leftovers of killed writes beside `path`, then `check_output_dir`."""
    p = Path(path)
    if p.name:
        clean_leftovers(p.parent, p.name)
    return check_output_dir(flag, path, kind)


@contextlib.contextmanager
def locked_output(flag: str, path, kind: str):
    """For the life of a job writing output folder `path` (the value of `flag`) of `kind`: check
    it without writing anything (`check_output_dir`), take its lock (`output_lock`), then clean
    killed writes' leftovers and check again (`prepare_output_dir`). Yields that answer."""
    check_output_dir(flag, path, kind)
    with output_lock(flag, path):
        yield prepare_output_dir(flag, path, kind)


def make_temp_dir(out, kind: str) -> Path:
    """Create the temporary sibling `.NAME.tmp-PID-XXXX` of folder `out`, with its marker."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=out.parent))
    tmp.chmod(0o755)
    write_marker(tmp, kind)
    return tmp


def open_job_dir(out, kind: str, state: str, resume: bool) -> tuple[Path, bool]:
    """Where a resumable job (a sweep, a bifurcation) writes, once its input is checked:
    `state` is prepare_output_dir's answer for `out`. A rerun over an earlier folder of ours
    grows in a temporary sibling (`commit_dir` swaps it in at the end, so the earlier one stays
    whole until then); a new folder, or ours with `resume`, is written in place, marked, with a
    killed run's leftovers cleaned. Returns (target folder, whether it replaces `out`)."""
    out = Path(out)
    if state == "ours" and not resume:
        return make_temp_dir(out, kind), True
    out.mkdir(parents=True, exist_ok=True)
    if state != "ours":
        write_marker(out, kind)
    else:
        unseal(out)  # rewritten in place from here; sealed again when the job finishes
    clean_leftovers(out)  # a killed job's temporary folders (the sweep's case folders)
    return out, False


def commit_dir(tmp, out, flag: str, kind: str) -> Path:
    """Put the finished folder `tmp` in place at `out`, replacing an empty folder or an earlier
    one of this program of `kind` (checked again here: the disk may have changed meanwhile).
    At every moment the old or the new folder is whole on disk."""
    tmp, out = Path(tmp), Path(out)
    seal(tmp)
    try:
        state = check_output_dir(flag, out, kind)
    except ConfigError as refusal:
        # Something not ours appeared at `out` during the job: it stays, and so do the finished
        # results, under a name of their own beside it.
        kept = out.with_name(f"{out.name}-finished-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}")
        os.rename(tmp, kept)
        raise ConfigError(f"{refusal}; this job's finished results are kept in {kept}") from None
    if state != "ours":
        os.replace(tmp, out)  # onto nothing or an empty folder
        return out
    aside = out.with_name(f".{out.name}.old-{os.getpid()}-{secrets.token_hex(4)}")
    os.rename(out, aside)
    try:
        os.rename(tmp, out)
    except BaseException:
        os.rename(aside, out)
        raise
    shutil.rmtree(aside, ignore_errors=True)
    return out


def lock_path(path) -> Path:
    """The lock file of output folder `path`: `.NAME.lock` beside it, so that it stays put while
    the folder is renamed aside and replaced (commit_dir)."""
    p = Path(path).absolute()
    return p.parent / f".{p.name}.lock"


@contextlib.contextmanager
def output_lock(flag: str, path):
    """Hold an exclusive lock (fcntl.flock) on output folder `path` (the value of `flag`) for the
    life of a job: a second job on the same folder, resumed or not, is refused with ConfigError
    naming the holder's pid, instead of the two interleaving their writes. The lock file holds
    the pid; it is removed when the lock is released. The kernel drops the lock of a killed
    process, so a stale file never blocks. Creates the folder's parent if it is missing."""
    lock = lock_path(path)
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            raise ConfigError(
                f"{flag} {path}: another gearbox-mbs job (pid {holder}) is writing this folder (lock {lock.name}); "
                "allowed one job per folder: wait for it to finish, or choose another folder"
            ) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the previous holder removed the file between our open and lock: again
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield lock
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)


def pid_alive(pid: int) -> bool:
    """True when process `pid` exists and is not a zombie (Linux /proc; elsewhere kill(pid, 0))."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[-1].split()[0] != "Z"


def clean_leftovers(parent, name: str | None = None) -> list[Path]:
    """Remove the temp and aside folders of killed writes in `parent` (only those of `name`
    when given): folders named `.NAME.tmp-PID-XXXX` or `.NAME.old-PID-XXXX` holding the marker,
    whose process PID is gone. An aside folder whose replacement never arrived (no `NAME`) is
    renamed back to `NAME` instead. Returns the folders removed or restored; never raises OSError."""
    parent = Path(parent)
    try:
        entries = sorted(parent.iterdir())
    except OSError:
        return []
    handled = []
    for entry in entries:
        m = _LEFTOVER.match(entry.name)
        if not m or (name is not None and m["name"] != name):
            continue
        if entry.is_symlink() or not entry.is_dir() or marker_kind(entry) is None:
            continue
        pid = int(m["pid"])
        if pid != os.getpid() and pid_alive(pid):
            continue  # another process is writing it now
        target = parent / m["name"]
        try:
            if m["what"] == "old" and not os.path.lexists(target):
                os.rename(entry, target)
            else:
                shutil.rmtree(entry)
        except OSError:
            continue
        handled.append(entry)
    return handled


def safe_name(text: str) -> str:
    """A folder name from free text (config values, --param values): characters outside
    [A-Za-z0-9._+-] become '-', runs of dots one dot, no leading dot."""
    s = re.sub(r"[^A-Za-z0-9._+-]", "-", str(text))
    s = re.sub(r"\.{2,}", ".", s).lstrip(".")
    return s or "-"


def child_dir(base, name: str, flag: str = "--out") -> Path:
    """`base / safe_name(name)`, checked to resolve to a direct child of `base`."""
    base = Path(base)
    p = base / safe_name(name)
    if len(os.fsencode(p.name)) > MAX_NAME_BYTES:
        raise ConfigError(
            f"{flag} {base}: case folder name {p.name[:40]}... has {len(os.fsencode(p.name))} bytes, allowed at most "
            f"{MAX_NAME_BYTES} (file systems allow 255, the temporary folder's prefix and suffix take the rest)"
        )
    if p.resolve().parent != base.resolve():
        raise ConfigError(f"{flag} {base}: case folder {name!r} would lie outside it")
    return p


def check_output_file(flag: str, path, written_here) -> Path:
    """Check that file `path` (the value of `flag`) may be written: not a folder, under a
    writable folder, and either new or a file this program wrote (`written_here(Path) -> bool`).
    Raises ConfigError without touching the disk."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{flag} {path}: is a folder; allowed a file name")
    parent = p.absolute().parent
    if parent.exists() and not parent.is_dir():
        raise ConfigError(f"{flag} {path}: {p.parent} is a file, not a folder; allowed a file in a writable folder")
    if not parent.exists():
        raise ConfigError(f"{flag} {path}: folder {p.parent} does not exist; allowed a file in an existing folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{flag} {path}: folder {p.parent} is not writable; allowed a file in a writable folder")
    if os.path.lexists(p) and (p.is_symlink() or not written_here(p)):
        raise ConfigError(
            f"{flag} {path}: file exists and gearbox-mbs did not write it; allowed a new file name "
            f"or one gearbox-mbs wrote"
        )
    return p


def tag_png(data: bytes, value: str) -> bytes:
    """PNG bytes with a tEXt chunk (key PNG_TEXT_KEY, `value`) after the IHDR chunk."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("data: not a PNG")
    ihdr_end = 8 + 12 + struct.unpack(">I", data[8:12])[0]
    body = b"tEXt" + PNG_TEXT_KEY.encode("latin-1") + b"\0" + value.encode("latin-1")
    chunk = struct.pack(">I", len(body) - 4) + body + struct.pack(">I", zlib.crc32(body))
    return data[:ihdr_end] + chunk + data[ihdr_end:]


def png_tagged(path) -> bool:
    """True when file `path` is a PNG carrying this program's tEXt chunk (see `tag_png`)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(8) != b"\x89PNG\r\n\x1a\n":
                return False
            while True:
                head = fh.read(8)
                if len(head) < 8:
                    return False
                length, ctype = struct.unpack(">I", head[:4])[0], head[4:]
                if ctype in (b"IDAT", b"IEND"):
                    return False
                if ctype == b"tEXt" and fh.read(length).split(b"\0", 1)[0] == PNG_TEXT_KEY.encode("latin-1"):
                    return True
                fh.seek(length + 4 if ctype != b"tEXt" else 4, os.SEEK_CUR)
    except OSError:
        return False
