"""Runs an Atoll job in a separate process, so that not even a native failure can take the
caller (an artist's Blender session) down with it.

    python -m atoll.worker KIND SPEC RESULT.npz [--parent]

KIND is a job kind of atoll.jobs (``island``, ``erosion``, ``ecosystem``); SPEC is the job's inputs as its
``save_spec`` writes them (.npz; for ``island`` also a scene file, .json). The result goes to
RESULT.npz and the exit status is 0; on bad input the error message is printed on stderr and
the status is 2; a cancelled run exits with 3, one out of memory with 4, one whose files could
not be written with 5, any other failure with 1. With ``--parent``, stdin is the caller's
control line ("cancel", or its end, stops the run) and stdout carries "progress <0..1>" lines.

``WorkerProcess`` is the caller's side (atoll.jobs uses it); ``run_island`` a shortcut.
"""

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import traceback

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_CANCELLED = 3
EXIT_NO_MEMORY = 4
EXIT_FILES = 5
PROGRESS_INTERVAL = 0.1  # s between progress lines
CANCEL_GRACE = 10.0  # s a cancelled worker has to stop before it is killed


class WorkerProcess:
    """A job of atoll.jobs running in a child process: ``progress``, ``cancel()`` (returns at once)
    and ``wait_for_outcome()``, which gives the job's JobOutcome or raises what the child reported
    (SceneError for bad input, with the same message as in-process; atoll.Cancelled; MemoryError;
    OSError; RuntimeError for a crash, a timeout or any other failure)."""

    def __init__(self, job, python=None, timeout=None):
        self.kind = job.kind
        self._job_class = type(job)
        self._timeout = timeout
        self._folder = tempfile.mkdtemp(prefix=f"atoll-{self.kind}-job-")
        spec_path = os.path.join(self._folder, "spec.npz")
        self._result_path = os.path.join(self._folder, "result.npz")
        self.progress = 0.0
        self.cancelled = False
        self._cancel_time = None
        self._stderr = []
        try:
            job.save_spec(job.spec, spec_path)
            env = dict(os.environ)
            package_root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
            env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
            command = [python or sys.executable, "-m", "atoll.worker", self.kind, spec_path, self._result_path, "--parent"]
            try:
                self._process = subprocess.Popen(
                    command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
                )
            except OSError as err:
                raise RuntimeError(f"the {self.kind} job failed: cannot start {command[0]}: {err}") from None
        except BaseException:
            shutil.rmtree(self._folder, ignore_errors=True)
            raise
        self._started = time.monotonic()
        self._readers = [
            threading.Thread(target=self._read_progress, daemon=True),
            threading.Thread(target=self._read_errors, daemon=True),
        ]
        for reader in self._readers:
            reader.start()

    def _read_progress(self):
        for line in self._process.stdout:
            if line.startswith("progress "):
                with contextlib.suppress(IndexError, ValueError):
                    self.progress = float(line.split()[1])

    def _read_errors(self):
        for line in self._process.stderr:
            self._stderr.append(line)

    def cancel(self):
        """Tell the child to stop; never waits for it."""
        if self._cancel_time is not None:
            return
        self._cancel_time = time.monotonic()
        try:
            self._process.stdin.write("cancel\n")
            self._process.stdin.close()
        except (OSError, ValueError):  # the child has already gone
            pass

    def wait_for_outcome(self):
        """Wait for the child to end; its JobOutcome, or the error it reported."""
        try:
            timed_out = False
            while True:
                try:
                    status = self._process.wait(timeout=0.05)
                    break
                except subprocess.TimeoutExpired:
                    now = time.monotonic()
                    if self._cancel_time is not None and now - self._cancel_time > CANCEL_GRACE:
                        self._process.kill()
                    elif self._timeout is not None and now - self._started > self._timeout:
                        timed_out = True
                        self._process.kill()
            for reader in self._readers:
                reader.join(5.0)
            message = "".join(self._stderr).strip()
            if timed_out:
                raise RuntimeError(f"the {self.kind} job did not finish within {self._timeout} s")
            if status == 0:
                return self._job_class.load_result(self._result_path)
            if status == EXIT_BAD_INPUT:
                raise _bad_input(message)
            if status == EXIT_CANCELLED or self._cancel_time is not None:
                from ._atoll import Cancelled

                self.cancelled = True
                raise Cancelled("cancelled")
            if status == EXIT_NO_MEMORY:
                raise MemoryError(message)
            if status == EXIT_FILES:
                raise OSError(message)
            if status < 0:
                raise RuntimeError(f"the {self.kind} job crashed (signal {-status}): {message[-2000:]}")
            raise RuntimeError(f"the {self.kind} job failed (exit {status}): {message[-2000:]}")
        finally:
            for stream in (self._process.stdin, self._process.stdout, self._process.stderr):
                with contextlib.suppress(OSError, ValueError):
                    stream.close()
            shutil.rmtree(self._folder, ignore_errors=True)


def run_island(scene, timeout=600, python=None):
    """Generates an island in a child process; returns an atoll.Island.

    Raises SceneError for bad input (same message as in-process) and RuntimeError if the child
    failed in any other way (crash, timeout), with what it printed.
    """
    from .jobs import IslandJob

    return IslandJob(scene, worker=True, python=python, timeout=timeout).run().result


# -- the child's side --


def _watch_stdin(token):
    for line in sys.stdin:
        if line.strip() == "cancel":
            break
    token.cancel()  # "cancel", or the caller closed the pipe (it has gone)


def _bad_input(stderr):
    """The SceneError a child reported on its last line of stderr (see _exit_status)."""
    from .scene import SceneError, scene_error

    lines = stderr.splitlines()
    try:
        fields = json.loads(lines[-1])
    except (IndexError, ValueError):
        return SceneError(stderr)
    if fields.get("path") and fields.get("detail") is not None:
        return scene_error(fields["path"], fields["detail"])
    return SceneError(fields.get("message", stderr))


def _exit_status(error):
    from ._atoll import Cancelled

    if isinstance(error, Cancelled):
        return EXIT_CANCELLED
    if isinstance(error, ValueError):  # SceneError and every other refusal of the inputs
        # The last line: the error as data, so that the caller raises it with its path and detail.
        fields = {"message": str(error), "path": getattr(error, "path", None), "detail": getattr(error, "detail", None)}
        print(json.dumps(fields), file=sys.stderr)
        return EXIT_BAD_INPUT
    if isinstance(error, MemoryError):
        print(f"not enough memory: {error}", file=sys.stderr)
        return EXIT_NO_MEMORY
    if isinstance(error, OSError):
        print(str(error), file=sys.stderr)
        return EXIT_FILES
    traceback.print_exception(error, file=sys.stderr)
    return EXIT_FAILED


def main(argv):
    from . import jobs
    from ._atoll import Job

    args = [a for a in argv[1:] if a != "--parent"]
    parent = len(args) != len(argv) - 1
    if len(args) != 3 or args[0] not in jobs.KINDS:
        print(__doc__, file=sys.stderr)
        return EXIT_FAILED
    kind, spec_path, result_path = args
    job_class = jobs.KINDS[kind]
    token = Job()
    done = {}

    def work():
        start = time.perf_counter()
        try:
            spec = job_class.load_spec(spec_path)
            result, paths = job_class.compute(spec, token)
            outcome = jobs.JobOutcome(result, dict(paths), time.perf_counter() - start)
            job_class.save_result(outcome, result_path)
        except BaseException as err:
            done["error"] = err

    thread = threading.Thread(target=work, name=f"atoll-{kind}", daemon=True)
    thread.start()
    if parent:
        threading.Thread(target=_watch_stdin, args=(token,), daemon=True).start()
    while thread.is_alive():
        thread.join(PROGRESS_INTERVAL)
        if parent and thread.is_alive():
            print(f"progress {token.progress:.4f}", flush=True)
    return _exit_status(done["error"]) if "error" in done else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
