"""One writer per workdir: an advisory lock the kernel releases when its process dies.

`flock` on `<workdir>/.lock`: a second run on a locked workdir is refused with the
holder's pid, and a SIGKILLed run never blocks its own resume (the kernel drops
the lock with the process). A lock file unlinked under a holder would let a second
process lock a new file of the same name: the holder checks (`check`) that the file is
still the one it holds, and stops if not.
"""

from __future__ import annotations

import contextlib
import fcntl
import os

LOCK_NAME = ".lock"


class WorkdirLocked(RuntimeError):
    """Another process holds the workdir."""


class WorkdirLock:
    """Held from `acquire()` to `release()` (or the process's end)."""

    def __init__(
        self,
        workdir: str,
        name: str = LOCK_NAME,
        holder: str = "another run",
        fix: str = "or choose another --config.workdir",
    ):
        """Args: the folder; the lock file's name in it; who holds such a lock, and the way out, for the error."""
        self.path = os.path.join(workdir, name)
        self._holder, self._fix = holder, fix
        self._fd: int | None = None

    def acquire(self) -> WorkdirLock:
        """Takes the lock now, or raises `WorkdirLocked` naming the holder."""
        os.makedirs(os.path.dirname(self.path), exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise WorkdirLocked(
                f"{os.path.dirname(self.path)} is in use by {self._holder} (pid {holder}): wait for it to finish, "
                f"stop it, {self._fix}."
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def check(self, doing: str = "trained") -> None:
        """Raises `WorkdirLocked` if the lock file is no longer the one this lock holds (deleted or replaced since:
        a second writer could then take a lock of its own beside this one)."""
        if self._fd is None:
            return
        try:
            now = os.stat(self.path)
        except FileNotFoundError:
            now = None
        held = os.fstat(self._fd)
        if now is None or (now.st_ino, now.st_dev) != (held.st_ino, held.st_dev):
            raise WorkdirLocked(
                f"{self.path} was removed or replaced while this process {doing}, so another one may be writing in "
                f"{os.path.dirname(self.path)} beside it: this one stops here. Make sure only one runs there, then "
                "rerun to resume."
            )

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def abandon(self) -> None:
        """Releases the lock and removes its file, and the folder too where nothing else is in it (a run that
        made its workdir and never started)."""
        self.release()
        with contextlib.suppress(OSError):
            os.remove(self.path)
            os.rmdir(os.path.dirname(self.path))

    def __enter__(self) -> WorkdirLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
