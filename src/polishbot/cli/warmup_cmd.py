"""``polishbot warmup``: compile the simulator's kernels now, so that the next job starts at once."""

from __future__ import annotations

import click


@click.command()
@click.option(
    "--processes",
    type=click.IntRange(1, 64),
    default=2,
    show_default=True,
    help="Processes that compile at once, each a share of the kernels.",
)
def warmup(processes: int) -> None:
    """Compile the simulator's kernels (numba) for the installed sources and plugins into their
    cache, which every later run loads. `polishbot simulate` does it at its first run when it is
    needed, and says so; after an install, or an edit of polishbot's or a plugin's sources, this
    does it ahead.

    Exit codes: 0 compiled (or already), 2 a plugin that cannot be compiled (one line naming it),
    4 numba cannot compile polishbot's own kernels here (one line; jobs then run interpreted)."""
    from polishbot.cli.exits import EXIT_MACHINE
    from polishbot.kernels import CompileError
    from polishbot.sim import warmup as w

    folder = w.marker()
    w.compile_plugins()
    try:
        took = w.warm(processes)
    except CompileError as exc:
        click.echo(f"polishbot: error: {exc}; jobs will run interpreted (slower, the same results)", err=True)
        raise click.exceptions.Exit(EXIT_MACHINE) from None
    where = f" in {folder.parent}" if folder is not None else " (numba's cache, where numba chose it)"
    click.echo(f"polishbot: the kernels are compiled{where}: {took:.1f} s", err=True)
