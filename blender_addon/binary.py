"""Finding the slicerig program and running it with progress feedback."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import time

EXE = "slicerig.exe" if os.name == "nt" else "slicerig"
HERE = os.path.dirname(os.path.abspath(__file__))


class SlicerigError(Exception):
    """A failure to show the user as it is (one line, no traceback)."""


def _make_executable(path: str) -> bool:
    """Zip extraction drops the executable bit; put it back when we may."""
    if os.name == "nt" or os.access(path, os.X_OK):
        return True
    try:
        mode = os.stat(path).st_mode
        os.chmod(path, mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    except OSError:
        return False
    return os.access(path, os.X_OK)


def bundled_candidates() -> list[str]:
    return [os.path.join(HERE, EXE), os.path.join(HERE, "bin", EXE)]


def find(pref_path: str = "") -> str:
    """The slicerig program: the preference if set, else PATH, else next to the add-on.

    Raises SlicerigError with a message telling the user what to do when there is none.
    """
    pref_path = (pref_path or "").strip()
    if pref_path:
        path = os.path.abspath(os.path.expanduser(pref_path))
        if os.path.isdir(path):
            path = os.path.join(path, EXE)
        if not os.path.isfile(path):
            raise SlicerigError(
                f"slicerig program not found at '{path}' (the path set in "
                "Edit > Preferences > Add-ons > slicerig): fix or clear it"
            )
        if not _make_executable(path):
            raise SlicerigError(f"'{path}' is not executable (chmod +x it)")
        return path
    found = shutil.which("slicerig")
    if found:
        return found
    for path in bundled_candidates():
        if os.path.isfile(path) and _make_executable(path):
            return path
    raise SlicerigError(
        "slicerig program not found: set its path in Edit > Preferences > Add-ons > "
        f"slicerig, put it on PATH, or copy it next to the add-on ({HERE})"
    )


def _error_line(stderr: str, returncode: int) -> str:
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    own = [ln for ln in lines if ln.startswith("slicerig:")]
    if own:
        return own[-1]
    if lines:
        return "slicerig: " + lines[-1]
    if returncode < 0:
        return f"slicerig: killed by signal {-returncode}"
    kind = {1: "internal or output error", 2: "bad input"}.get(returncode, "failed")
    return f"slicerig: {kind} (exit code {returncode})"


def run(program: str, args: list[str], progress=None, span=(0.0, 1.0), timeout=None) -> str:
    """Run `program args...`; returns its stdout, raises SlicerigError on failure.

    While it runs, `progress(fraction)` is called every ~0.1 s with a value that creeps
    from span[0] towards span[1] (slicerig does not report its own progress).
    """
    kwargs = {}
    if os.name == "nt":
        kwargs["creationflags"] = getattr(subprocess, "CREATE_NO_WINDOW", 0)
    try:
        proc = subprocess.Popen(
            [program, *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            **kwargs,
        )
    except OSError as exc:
        raise SlicerigError(f"cannot start slicerig ({program}): {exc.strerror or exc}") from None
    t0 = time.monotonic()
    lo, hi = span
    while True:
        try:
            out, err = proc.communicate(timeout=0.1)
            break
        except subprocess.TimeoutExpired:
            elapsed = time.monotonic() - t0
            if timeout is not None and elapsed > timeout:
                proc.kill()
                proc.communicate()
                raise SlicerigError(f"slicerig: gave up after {timeout:.0f} s") from None
            if progress is not None:
                progress(lo + (hi - lo) * elapsed / (elapsed + 10.0))
    if proc.returncode != 0:
        raise SlicerigError(_error_line(err, proc.returncode))
    if progress is not None:
        progress(hi)
    return out


def version(program: str) -> str:
    try:
        return run(program, ["--version"], timeout=10).strip()
    except SlicerigError as exc:
        return str(exc)
