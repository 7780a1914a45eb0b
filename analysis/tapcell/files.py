"""Writing a file so that a full disk or a kill never leaves it half written: the new
text goes to a temporary file beside it, is flushed to the disk, and only then takes the
file's name (os.replace is atomic on one file system).  On failure the old file is as
it was, the temporary one is removed and the OSError goes to the caller."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path


def write_text_atomic(path, text: str) -> None:
    """Replace the file path with text (UTF-8), all or nothing."""
    path = Path(path)
    if not path.parent.is_dir():    # else mkstemp's error names the temporary file
        raise FileNotFoundError(errno.ENOENT, "no such folder", str(path.parent))
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                       suffix=".partial")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text)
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
