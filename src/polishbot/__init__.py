"""polishbot: planning, control and simulation of a polishing robot in an unstructured environment.

The package follows the parts of the system, each a subpackage whose dependencies point one way::

    robot        kinematics and Lagrangian dynamics of the d1-θ2-θ3 arm   (numeric core)
    planning     S-curve feed profiles and paths along the shell          (numeric core)
    control      PID, HSIC and the discrete plants they are tested on     (numeric core)
    environment  workpiece surfaces                                       (numeric core)
    sensing      ultrasonic rangefinders and the wall estimator           (numeric core)
    sim          the closed-loop simulation                               (numeric core)
    io           TOML/CSV files, atomic writes                            (file formats)
    report       plots and HTML reports                                   (presentation)
    cli          the ``polishbot`` command                                (presentation)

SI units and radians are used everywhere inside; :mod:`polishbot.units` converts at the edges.

The numeric core needs numpy, scipy, pydantic and numba (which compiles its kernels,
:mod:`polishbot.kernels`); the file formats, plots and the command load only where used.
"""

from importlib.metadata import PackageNotFoundError, version

from polishbot import _numba_cache

# numba's cache folder is named after these sources before numba is imported, so that a kernel
# is never loaded compiled from sources that have changed since (polishbot._numba_cache).
_numba_cache.configure()

try:
    __version__ = version("polishbot")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
