"""The ``polishbot`` command line (click). Only this layer prints and sets exit codes.

It also owns the process-wide settings of a command's run. One is made here, before numpy is
imported: numpy's advice that its large arrays use transparent huge pages is turned off
(``NUMPY_MADVISE_HUGEPAGE=0``, numpy's documented switch, read once at its import; a value the
user set is kept). Under Linux's usual ``defrag = madvise`` policy, each such page costs the
kernel a search for 2 MB of contiguous memory and its zeroing at the first touch. The simulator
makes arrays of a million rows and frees them again, so the full coverage spent 4–6 s of its
14–17 s in the kernel with the advice, and 1.1 s without it (the `simulated` line 10.9–11.5 s
against 14.4–17.8 s, in turn). The variable is inherited by the processes a command starts
(the compile helper, a sweep's workers). The numeric core, imported as a library, leaves numpy
as the host process configured it.
"""

import os

os.environ.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")
