"""Atomic outputs: files written under temporary names beside their targets and renamed into
place together when all are complete, so that a failed write leaves the folder as it was."""

import contextlib
import os
import tempfile


def _umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class StagedFiles:
    """The files one call writes into one folder; see ``staged_files``."""

    def __init__(self, folder):
        self.folder = os.fspath(folder)
        self._created = []
        self._files = []  # (temporary, target)

    def _make_folder(self):
        missing = []
        path = os.path.abspath(self.folder)
        while not os.path.exists(path):
            missing.append(path)
            path = os.path.dirname(path)
        if not os.path.isdir(path):
            raise OSError(f"cannot create output folder '{self.folder}': '{path}' is not a folder")
        for p in reversed(missing):
            os.mkdir(p)
            self._created.append(p)

    def stage(self, name):
        """Reserves ``name`` in the folder; returns the temporary path to write it to."""
        target = os.path.join(self.folder, name)
        if os.path.lexists(target) and not os.path.isfile(target):
            raise OSError(f"cannot write '{target}': it exists and is not a regular file (a folder?)")
        fd, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=self.folder)
        os.close(fd)
        self._files.append((temporary, target))
        return temporary

    def _commit(self):
        for temporary, _ in self._files:
            os.chmod(temporary, 0o666 & ~_umask())
        for temporary, target in self._files:
            os.replace(temporary, target)

    def _abandon(self):
        for temporary, _ in self._files:
            with contextlib.suppress(OSError):
                os.remove(temporary)
        for p in reversed(self._created):
            with contextlib.suppress(OSError):
                os.rmdir(p)  # only if empty


@contextlib.contextmanager
def staged_files(folder):
    """``with staged_files(folder) as out: write(out.stage("a.exr"))``: every staged file replaces
    its target when the block ends normally; if it raises, none does and the folder is as it was."""
    staged = StagedFiles(folder)
    staged._make_folder()
    try:
        yield staged
        staged._commit()
    except BaseException:
        staged._abandon()
        raise
