# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""What every command-line tool of snet_ros shares: arguments, progress and output checks."""

import argparse
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time
from typing import Optional, Sequence


def command_line_args(args: Optional[Sequence[str]] = None) -> list[str]:
    """Return the tool's own arguments: ``args`` (or ``sys.argv[1:]``) without ROS arguments.

    ``ros2 run snet_ros replay ... --ros-args -r __node:=x`` appends ROS arguments that argparse
    would refuse. rclpy strips them when it is importable; otherwise every ``--ros-args ...``
    block (up to ``--`` or the end) is dropped here by the same rule.
    """
    argv = list(sys.argv[1:] if args is None else args)
    try:
        from rclpy.utilities import remove_ros_args
    except Exception:  # noqa: BLE001 - no (working) rclpy: strip by hand
        remove_ros_args = None
    if remove_ros_args is not None:
        # remove_ros_args keeps argv[0]; give it a placeholder and drop it again.
        return list(remove_ros_args(args=['_'] + argv))[1:]
    out, skipping = [], False
    for arg in argv:
        if arg == '--ros-args':
            skipping = True
        elif skipping and arg == '--':
            skipping = False
        elif not skipping:
            out.append(arg)
    return out


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line: ``prog: error: ... (see --help)``.

    Exit code 2 as argparse's; the usage block it prints by default is 10 lines for
    ``replay``, and the tools' rule is one line on error.
    """

    def error(self, message):
        """Print one line and exit with code 2."""
        text = ' '.join(str(message).split())
        self.exit(2, f'{self.prog}: error: {text} (see {self.prog} --help)\n')


class ProgressLog:
    """Progress lines on stderr that do not bury a quick error line.

    On a terminal a single status line is rewritten in place and cleared by :meth:`fail`, so
    an error leaves exactly its own line. On a pipe or file (CI, ``nohup``) the lines are
    held for the first ``hold_s`` seconds and dropped by a :meth:`fail` in that time, so bad
    input (found before the work starts) still prints one line; after that they are written
    as they come, so a run of hours shows its progress while it runs.
    """

    def __init__(self, quiet=False, stream=None, hold_s=10.0, clock=time.monotonic):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        try:
            self.tty = self.stream.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.lines = []
        self._shown = False
        self._clock = clock
        self._release_at = clock() + float(hold_s)
        self._streaming = False

    def __call__(self, text):
        """Show (terminal) or keep (pipe) one progress line."""
        if self.quiet:
            return
        text = str(text)
        if self.tty:
            self.stream.write('\r\x1b[K' + text.splitlines()[-1] if text else '\r\x1b[K')
            self.stream.flush()
            self._shown = True
        else:
            self.lines.append(text)
            if self._streaming or self._clock() >= self._release_at:
                self._streaming = True
                self._write_kept()

    def _write_kept(self):
        for line in self.lines:
            self.stream.write(line + '\n')
        self.lines = []
        self.stream.flush()

    def done(self):
        """End a successful run: keep the last status line, or write the kept lines."""
        if self.tty and self._shown:
            self.stream.write('\n')
        self._write_kept()
        self._shown = False

    def fail(self):
        """End a failed run: clear the status line; drop held lines unless the hold is over."""
        if self.tty and self._shown:
            self.stream.write('\r\x1b[K')
            self.stream.flush()
        if not self.tty and self._clock() >= self._release_at:
            self._write_kept()   # a long run: its progress belongs above its error
        self.lines = []
        self._shown = False


def output_problem(path, kind='file'):
    """Why ``path`` cannot be written as a new ``kind`` ('file' or 'folder'), else None.

    Checked before a tool starts its work, so a bad output path costs nothing: the path must
    not be a folder (for a file) or a file (for a folder), the nearest existing folder above
    it must be a writable folder, and an existing file must be writable.
    """
    path = Path(os.path.abspath(path))
    if path.exists():
        if kind == 'file' and path.is_dir():
            return f'{path} is a folder, expected a file name'
        if kind == 'folder' and not path.is_dir():
            return f'{path} exists and is not a folder'
        if not os.access(path, os.W_OK):
            return f'{path} is not writable'
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f'{parent} is not a folder, so {path} cannot be created'
    if not os.access(parent, os.W_OK | os.X_OK):
        return f'{parent} is not writable, so {path} cannot be written'
    # os.access says yes to root everywhere, and knows nothing of read-only mounts or /proc:
    # creating (and removing) a probe file is the check that holds for every user.
    try:
        fd, probe = tempfile.mkstemp(prefix='.snet-write-probe-', dir=parent)
    except OSError as err:
        return f'{parent} is not writable ({err.strerror}), so {path} cannot be written'
    os.close(fd)
    os.unlink(probe)
    return None


def replace_folder(tmp, out):
    """Move the finished folder ``tmp`` to ``out``, replacing an earlier ``out`` whole.

    The old folder is renamed aside first and removed only after ``tmp`` took its place, so
    a failure in between puts it back: ``out`` is always either the old or the new output.
    The caller has checked that ``out`` is one its tool wrote (its marker file).
    """
    tmp, out = Path(tmp), Path(out)
    if not out.exists():
        os.rename(tmp, out)
        return
    old = Path(tempfile.mkdtemp(prefix=f'.{out.name}.old-', dir=out.parent))
    os.rename(out, old / out.name)
    try:
        os.rename(tmp, out)
    except OSError:
        os.rename(old / out.name, out)
        raise
    finally:
        shutil.rmtree(old, ignore_errors=True)
