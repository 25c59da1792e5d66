"""Atomic files: everything the user asked to keep (checkpoints, logs, reports, videos) is written
to a temporary file in the target folder, flushed, then renamed over the target with
``os.replace`` (atomic on POSIX), so a crash never leaves a half-written file."""

from __future__ import annotations

import contextlib
import os
import tempfile


def _file_mode() -> int:
    um = os.umask(0)
    os.umask(um)
    return 0o666 & ~um


FILE_MODE = _file_mode()  # the permissions of a new file under this process's umask


@contextlib.contextmanager
def atomic_path(path: str, suffix: str = ""):
    """A temporary path in ``path``'s folder (usual permissions, not mkstemp's 0600) to write to;
    renamed over ``path`` when the block ends, removed if it raises."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=suffix or "-" + os.path.basename(path), dir=folder)
    os.close(fd)
    try:
        os.chmod(tmp, FILE_MODE)
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder, fsync, rename)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: str, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def save_figure(fig, path: str, dpi: int = 110) -> None:
    """Save a matplotlib figure as PNG to ``path`` atomically and close it."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
