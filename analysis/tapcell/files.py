"""Writing a file so that a full disk or a kill never leaves it half written: the new
text goes to a temporary file beside it, is flushed to the disk, and only then takes the
file's name (os.replace is atomic on one file system).  On failure the old file is as
it was, the temporary one is removed and the OSError goes to the caller.  A folder of
files that belong together (a carried run) is written whole beside its old self and then
takes its name (replace_folder).  strict_json writes what JSON can hold: NaN as null."""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

ASIDE = ".replaced"     # the suffix of a folder set aside by replace_folder


def write_text_atomic(path, text: str) -> None:
    """Replace the file path with text (UTF-8), all or nothing."""
    write_file_atomic(path, lambda out: out.write(text.encode("utf-8")))


def write_file_atomic(path, fill) -> None:
    """Replace the file path with what fill(binary file) writes into it, all or nothing."""
    path = Path(path)
    if not path.parent.is_dir():    # else mkstemp's error names the temporary file
        raise FileNotFoundError(errno.ENOENT, "no such folder", str(path.parent))
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                       suffix=".partial")
    try:
        with os.fdopen(handle, "wb") as out:
            fill(out)
            out.flush()
            os.fsync(out.fileno())
        if path.exists():       # mkstemp makes the file 0600; keep the file's mode
            os.chmod(partial, path.stat().st_mode & 0o7777)
        else:
            os.chmod(partial, 0o666 & ~_umask())
        os.replace(partial, path)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise


def save_figure(fig, path, **options) -> None:
    """A matplotlib figure into the file path (its format from the file's suffix), all
    or nothing."""
    path = Path(path)
    fmt = path.suffix[1:] or None
    write_file_atomic(path, lambda out: fig.savefig(out, format=fmt, **options))


def replace_folder(staged, target) -> None:
    """Let the complete folder staged take target's place.  Two renames: target steps
    aside as .NAME.replaced, staged takes its name, the old one is removed.  A kill
    between the renames leaves .NAME.replaced and no NAME: finish_replacing restores it."""
    staged, target = Path(staged), Path(target)
    _sync_folder(staged)
    _mend(target)
    aside = _aside(target)
    if target.exists():
        os.rename(target, aside)
    os.rename(staged, target)
    _sync_folder(target.parent)
    if aside.exists():
        shutil.rmtree(aside)


def finish_replacing(folder, echo=print, only=None) -> None:
    """Mend what a replace_folder stopped half way left in folder: an old folder set
    aside whose successor never took its name gets its name back; one whose successor
    did is removed.  only: mend these names alone (a writer's own, while other
    processes may be replacing theirs in the same folder)."""
    for aside in sorted(Path(folder).glob(".*" + ASIDE)):
        target = aside.with_name(aside.name[1:-len(ASIDE)])
        if only is not None and target.name not in only:
            continue
        if _mend(target):
            echo(f"{target}: restored as it was before an interrupted replacement")


def _mend(target: Path) -> bool:
    """Whether target had to get its name back from a replacement stopped half way."""
    aside = _aside(target)
    if not aside.exists():
        return False
    if target.exists():
        shutil.rmtree(aside)
        return False
    os.rename(aside, target)
    return True


def _aside(target: Path) -> Path:
    return target.with_name(f".{target.name}{ASIDE}")


def _sync_folder(folder: Path) -> None:
    """Flush a folder's entries (the renames into it) to the disk."""
    handle = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(handle)
    finally:
        os.close(handle)


def _umask() -> int:
    """The process's umask, read without changing it (Linux: /proc/self/status) where
    possible: setting it to read it would touch files other threads create meanwhile
    (snakemake runs its rules' Python in threads)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# A run folder's locks: lmp's check_cell holds RUN_LOCK for the run's life, tapcell dem
# holds DEM_LOCK around its lmp (a second file: the child's flock on the first would
# meet its parent's).  Advisory flocks, gone with the process that holds them.
RUN_LOCK = ".run.lock"
DEM_LOCK = ".dem.lock"


class FolderBusy(OSError):
    """Another process holds a run folder's lock; the message names it."""


def hold_lock(path, holder: str):
    """Takes the advisory lock on path (made if need be) and writes holder into it;
    returns the open file, which keeps the lock until it is closed or the process
    ends.  FolderBusy if another process holds it."""
    import fcntl
    handle = open(path, "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        who = handle.read().strip() or "a process"
        handle.close()
        raise FolderBusy(f"{Path(path).parent} is in use by another run ({who})") from None
    handle.seek(0)
    handle.truncate()
    handle.write(holder + "\n")
    handle.flush()
    return handle


def process_name(what: str) -> str:
    """'WHAT, pid N on HOST': a lock's holder, whom tapcell stop signals on its host."""
    import socket
    return f"{what}, pid {os.getpid()} on {socket.gethostname()}"


def holder_process(text: str) -> tuple[int, str] | None:
    """(pid, host) of a process_name text, None for another holder's text."""
    import re
    match = re.search(r"pid (\d+) on (\S+)$", text or "")
    return (int(match.group(1)), match.group(2)) if match else None


def lock_holder(path) -> str | None:
    """Who holds the lock on path (its text), or None if nobody does."""
    import fcntl
    try:
        handle = open(path)
    except FileNotFoundError:
        return None
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return handle.read().strip() or "a process"
    return None


def _plain(value):
    """numpy numbers and arrays, and paths, as JSON has them (json.dumps' default)."""
    import numpy as np
    from pathlib import PurePath
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, PurePath):
        return str(value)
    raise TypeError(f"not JSON: {type(value).__name__}")


def finite_or_null(value):
    """value with every NaN or infinity (numpy's too) as None: JSON has no NaN."""
    import numpy as np
    if isinstance(value, (np.generic, np.ndarray)):
        value = _plain(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v) for v in value]
    return value


def strict_json(value, indent: int | None = 1) -> str:
    """value as strict JSON (jq, JavaScript read it): NaN as null, numpy and paths plain."""
    return json.dumps(finite_or_null(value), indent=indent, allow_nan=False, default=_plain)


def number_rows(rows, width: int) -> np.ndarray:
    """Lines of a numeric table, each split into its words, as a (len(rows), width) float
    array.  ValueError names the first line that is not `width` numbers: counted line by
    line, since a reshape of all the numbers would re-chunk lines that all lack (or all
    have one more) number into other rows."""
    wrong = next((words for words in rows if len(words) != width), None)
    if wrong is not None:
        raise ValueError(f"the line '{' '.join(wrong)}' has {len(wrong)} words")
    try:
        return np.array([[float(w) for w in words] for words in rows],
                        dtype=float).reshape(len(rows), width)
    except ValueError:
        raise ValueError("a word is not a number") from None

