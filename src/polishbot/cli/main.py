"""Entry point of the ``polishbot`` command.

Errors a user can cause (:class:`~polishbot.errors.PolishbotError`, click's usage errors) end
in one line on stderr and exit code 2; the machine's trouble (a full disk, a permission, a file
gone meanwhile) in one line naming the path and exit code 4; never a traceback.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import click

from polishbot import __version__
from polishbot.cli.exits import EXIT_INTERRUPTED, EXIT_MACHINE, EXIT_TERMINATED, EXIT_USAGE
from polishbot.errors import MissingDependencyError, PolishbotError, SolverError


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, "--version", "-V", prog_name="polishbot")
def cli() -> None:
    """polishbot: plan, control and simulate a polishing robot in an unstructured environment.

    SI units inside; options and reports use mm, degrees and mm/s where marked.
    """


def _register() -> None:
    from polishbot.cli import (
        compare_cmd,
        export_cmd,
        reproduce_cmd,
        robot_cmd,
        sense_cmd,
        shell_cmd,
        simulate_cmd,
        sweep_cmd,
        tune_cmd,
        tune_force_cmd,
        warmup_cmd,
    )

    cli.add_command(robot_cmd.robot)
    cli.add_command(reproduce_cmd.reproduce)
    cli.add_command(tune_cmd.tune)
    cli.add_command(sense_cmd.sense)
    cli.add_command(simulate_cmd.simulate)
    cli.add_command(simulate_cmd.scenario)
    cli.add_command(compare_cmd.compare)
    cli.add_command(export_cmd.export)
    cli.add_command(sweep_cmd.sweep)
    cli.add_command(tune_force_cmd.tune_force)
    cli.add_command(warmup_cmd.warmup)
    cli.add_command(shell_cmd.shell)


_register()


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every ``finally`` runs: the atomic writes
    remove their partial files and folders (as for SIGINT's KeyboardInterrupt)."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated()


@contextmanager
def _terminate_cleanly() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated` while the command runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class _ToStderr(logging.Handler):
    """The library's log at INFO and above, one line each on the stderr of the moment."""

    def emit(self, record: logging.LogRecord) -> None:
        click.echo(f"polishbot: {record.getMessage()}", err=True)


def _show_library_log() -> None:
    """Show polishbot's log (a new shell's solve, a cache that cannot be written) on stderr: the
    CLI's, as the library only logs."""
    log = logging.getLogger("polishbot")
    if not any(isinstance(h, _ToStderr) for h in log.handlers):
        log.addHandler(_ToStderr(logging.INFO))
        log.setLevel(logging.INFO)
        log.propagate = False


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return the exit code (0 success, 2 bad input or usage, 3 a job the supervisor
    stopped, 4 the machine's trouble, 130 SIGINT, 143 SIGTERM)."""
    _show_library_log()
    try:
        with _terminate_cleanly():
            rc = cli.main(args=argv, prog_name="polishbot", standalone_mode=False)
    except Terminated:
        click.echo("polishbot: terminated (SIGTERM); nothing half-written is left", err=True)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        click.echo("polishbot: interrupted; nothing half-written is left", err=True)
        return EXIT_INTERRUPTED
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        click.echo(f"polishbot: error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except click.exceptions.Abort:
        click.echo("polishbot: interrupted; nothing half-written is left", err=True)
        return EXIT_INTERRUPTED
    except (MissingDependencyError, SolverError) as exc:
        click.echo(f"polishbot: error: {exc}", err=True)
        return EXIT_MACHINE
    except PolishbotError as exc:
        click.echo(f"polishbot: error: {exc}", err=True)
        return EXIT_USAGE
    except OSError as exc:
        # A file that cannot be read or written after the checks (a disk full, a folder removed
        # meanwhile): one line, and the atomic writes leave nothing half-written.
        where = f"{exc.filename}: " if exc.filename else ""
        click.echo(f"polishbot: error: {where}{exc.strerror or exc}", err=True)
        return EXIT_MACHINE
    return rc if isinstance(rc, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
