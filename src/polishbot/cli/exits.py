"""The ``polishbot`` command's exit codes, in one place (the README and each ``--help`` name them)."""

from __future__ import annotations

import signal

#: Done.
EXIT_OK = 0
#: Bad input, the user's to fix: one line naming the file, key or option, the value and the rule;
#: nothing written.
EXIT_USAGE = 2
#: A job the supervisor stopped: its folder is written, up to the retract; the reason is one line.
EXIT_ABORTED = 3
#: The machine's trouble: a disk full, a permission denied, a file gone meanwhile, numba unable
#: to compile; one line naming the path or the resource.
EXIT_MACHINE = 4
#: Stopped by SIGINT and by SIGTERM (128 + the signal, as a shell's): nothing half-written left.
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_TERMINATED = 128 + signal.SIGTERM
