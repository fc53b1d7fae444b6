"""``polishbot simulate``: the polishing job in closed loop, written to a run folder.

The folder (see :mod:`polishbot.report.run_folder`) appears only when complete. With
``--json`` stdout holds only the summary; the log lines go to stderr, and a progress bar too
when stderr is a terminal (nothing when it is not).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import click

from polishbot.cli.exits import EXIT_ABORTED

EMBEDDED = ("default", "full-coverage")
#: The cell presets (polishbot.sim.job.cell.PRESETS, named here so that --help imports no model).
PRESETS = ("ideal", "lab", "industrial")


class Registered(click.ParamType):  # type: ignore[type-arg]
    """A name in one of polishbot's registries (:mod:`polishbot.plugins`), looked up when the
    option is given (the plugins load then, not at every command's start)."""

    name = "NAME"

    def __init__(self, registry: str) -> None:
        self.registry = registry

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        from polishbot import plugins

        names = list(getattr(plugins, self.registry)())
        if value not in names:
            self.fail(f"{value!r} is not registered; choose from {', '.join(names)}", param, ctx)
        return value


@contextmanager
def progress_bar(label: str, total: int | None) -> Iterator[Callable[[int, int], None]]:
    """Yield a ``progress(done, total)`` callback: a bar on stderr if it is a terminal, else
    a callback that does nothing. With ``total`` None the bar starts at the first call, with
    the total that call gives (a job knows its samples once planned: not planned twice)."""
    if not sys.stderr.isatty():
        yield lambda done, total: None
        return
    with ExitStack() as stack:
        state: dict[str, Any] = {"done": 0, "bar": None}

        def start(length: int) -> Any:
            bar = click.progressbar(length=length, label=label, file=sys.stderr, show_eta=True)
            return stack.enter_context(bar)

        if total is not None:
            state["bar"] = start(total)

        def update(done: int, total_now: int) -> None:
            if state["bar"] is None:
                state["bar"] = start(total_now)
            state["bar"].update(done - state["done"])
            state["done"] = done

        yield update


def scenario_source(command: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--config FILE``, ``--scenario NAME`` and ``--cell PRESET`` (read by
    :func:`load_scenario`) to a command."""
    command = click.option(
        "--cell",
        type=click.Choice(PRESETS),
        default=None,
        help="Run on this cell preset instead of the scenario's [cell] preset (the scenario's own"
        " keys still override it): ideal, lab or industrial (docs/cells.md).",
    )(command)
    command = click.option(
        "--scenario",
        "embedded",
        type=click.Choice(EMBEDDED),
        default=None,
        help="An embedded scenario: the paper's job (default) or the whole surface with the deputy body.",
    )(command)
    return click.option(
        "--config",
        "config_file",
        type=click.Path(path_type=Path, dir_okay=False),
        default=None,
        help="Scenario TOML (see `polishbot scenario show default` for every key).",
    )(command)


@click.command()
@scenario_source
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Run folder to create; default: runs/<date-time>.",
)
@click.option(
    "--seed",
    type=click.IntRange(0, 2**63 - 1),
    default=None,
    help="Override the scenario's seed (the sensors' noise), in [0, 2^63).",
)
@click.option("--planner", type=click.Choice(["scurve", "trapezoid", "stop"]), default=None)
@click.option(
    "--controller",
    type=Registered("controllers"),
    default=None,
    help="A registered force controller: pid, hsic, extended-hsic or an installed plugin's.",
)
@click.option(
    "--actual-surface",
    "actual_file",
    type=click.Path(path_type=Path, dir_okay=False),
    default=None,
    help="The real wall's profile (CSV, x_m,y_m or x_mm,y_mm); the planning uses the drawing.",
)
@click.option(
    "--drawing",
    "drawing_opt",
    default=None,
    help="What the robot is told of the part: 'shell' (the [shell] section), a profile file (.csv or "
    ".dxf), or 'unknown'; overrides [workpiece] drawing.",
)
@click.option(
    "--jobs",
    type=click.IntRange(min=0),
    default=0,
    help="Processes for the passes of full coverage (0: one per CPU).",
)
@click.option("--json", "as_json", is_flag=True, help="Print only the summary JSON on stdout.")
def simulate(
    config_file: Path | None,
    embedded: str | None,
    cell: str | None,
    out_dir: Path | None,
    seed: int | None,
    planner: str | None,
    controller: str | None,
    actual_file: Path | None,
    drawing_opt: str | None,
    jobs: int,
    as_json: bool,
) -> None:
    """Run the polishing job in closed loop and write its run folder: the resolved scenario,
    summary.json, the time series (CSV and Parquet), the figures and report.html.

    Exit codes: 0 completed, 2 bad input (nothing written), 3 stopped by the supervisor (the
    folder is written, with everything up to the retract; the reason is one line on stderr), 4
    the machine's trouble (a disk full, a permission; one line naming the path)."""
    from polishbot import __version__

    scenario = load_scenario(config_file, embedded, cell)
    changes: dict[str, object] = {}
    if seed is not None:
        changes["seed"] = seed
    if planner is not None:
        changes["planning"] = scenario.planning.replace(planner=planner)
    if controller is not None:
        changes["control"] = scenario.control.replace(controller=controller)
    if drawing_opt is not None:
        changes["workpiece"] = scenario.workpiece.replace(drawing=drawing_opt)
    if changes:
        scenario = scenario.model_copy(update=changes)
    drawing = None
    # A file named in a scenario file is relative to that file's folder; on the command line, to
    # the working folder. The resolved scenario records the absolute path.
    base = config_file.parent if (config_file is not None and drawing_opt is None) else Path.cwd()
    if scenario.workpiece.is_file and not (base / scenario.workpiece.drawing).is_file():
        from polishbot.errors import ParameterError

        key = "--drawing" if drawing_opt is not None else f"{config_file}: workpiece.drawing"
        where = (base / scenario.workpiece.drawing).resolve()
        rule = f"no such file ({where}); a drawing is 'shell', 'unknown' or a .csv or .dxf file"
        raise ParameterError(key, scenario.workpiece.drawing, rule)
    loaded = load_and_note_drawing(scenario, base)
    if loaded is not None:
        drawing = loaded.path
        scenario = scenario.model_copy(
            update={"workpiece": scenario.workpiece.replace(drawing=str(loaded.file))}
        )

    actual = None
    if actual_file is not None:
        from polishbot.io import load_real_wall

        actual, notes = load_real_wall(actual_file)
        for note in notes:
            click.echo(f"polishbot: note: {note}", err=True)
    out = out_dir or Path("runs") / time.strftime("%Y%m%d-%H%M%S")
    if out.exists():
        raise click.UsageError(f"{out} exists; choose another --out")
    from polishbot.io import check_output_location, leftovers

    check_output_location(out, "--out", folder=True)
    for note in leftovers(out.parent if str(out.parent) else Path.cwd()):
        click.echo(f"polishbot: note: {note}", err=True)
    passes = scenario.coverage.passes
    spiral = scenario.coverage.strategy == "spiral"
    scenario, target = load_and_check_target(scenario, config_file, drawing)
    if scenario.workpiece.drawing != "unknown":
        check_drawing_in_reach(scenario, config_file, drawing, drawing_opt)
    elif actual is None:
        check_hidden_wall(scenario, config_file)
    check_shell(scenario, config_file, drawing)
    what = (
        "full coverage, a spiral"
        if spiral
        else ("the job" if passes == 1 else f"full coverage, {passes} passes")
    )
    scenario = prepare_kernels(scenario)
    from polishbot.kernels import CompileError
    from polishbot.report.run_folder import write_run_folder

    click.echo(f"polishbot {__version__}: simulating {what} (seed {scenario.seed}) …", err=True)
    t0 = time.perf_counter()
    try:
        result = run_work(scenario, out, actual, drawing, target, jobs, as_json)
    except CompileError as exc:  # a kernel the warm-up did not reach (a numba that changed)
        scenario = interpreted(scenario, exc)
        t0 = time.perf_counter()
        result = run_work(scenario, out, actual, drawing, target, jobs, as_json)
    wall = time.perf_counter() - t0
    m = result.metrics
    plan = getattr(result, "plan", None)
    if plan is not None:
        for i, (asked, used) in enumerate(zip(plan.feeds, m["feeds_used_m_s"], strict=True)):
            if used < asked * (1 - 1e-9):
                click.echo(
                    f"polishbot: note: section {i}'s feed {asked * 1e3:.4g} mm/s is capped at "
                    f"{used * 1e3:.4g} mm/s by its curvature (a·κ limit); the summary's feeds_used_m_s",
                    err=True,
                )
    rtf = m["cycle_time_s"] / wall if wall > 0 else float("inf")
    click.echo(
        f"simulated {m['cycle_time_s']:.2f} s in {wall:.1f} s (real-time factor {rtf:.3g}); writing {out}",
        err=True,
    )
    write_run_folder(out, result)
    aborted = m.get("status") == "aborted"
    if aborted:
        r = m["abort_reason"]
        met = ""
        if "wall_offset_mm" in r:
            off = r["wall_offset_mm"]
            met = (
                f"; the real wall there stands {abs(off):.2f} mm "
                f"{'proud of' if off >= 0 else 'below'} the wall it planned on "
                f"at s = {r['wall_s_mm']:.1f} mm; "
                f"{r['unpolished_mm']:.0f} mm of the meridian left unpolished"
            )
        click.echo(
            f"polishbot: aborted: {r['message']} at t = {r['t_s']:.3f} s, s = {r['s_mm']:.1f} mm "
            f"(tool at x = {r['x_mm']:.1f}, y = {r['y_mm']:.1f} mm){met}; the tool retracted",
            err=True,
        )
    else:
        click.echo("polishbot: completed", err=True)
    if as_json:
        click.echo(json.dumps(m, indent=2))
        if aborted:
            raise click.exceptions.Exit(EXIT_ABORTED)
        return
    click.echo(f"results in {out} (report.html)")
    for key in (
        "status",
        "scan_time_s",
        "profile_error_rms_mm",
        "cycle_time_s",
        "path_error_rms_mm",
        "force_error_rms_N",
        "gamma_estimation_rms_deg",
        "residual_vibration_mm",
        "removal_uniformity",
    ):
        v = m.get(key)  # full coverage has no scan or profile of its own
        shown = (
            ", ".join(f"{x:.4g}" for x in v)
            if isinstance(v, list)
            else ("—" if v is None else (v if isinstance(v, str) else f"{v:.4g}"))
        )
        click.echo(f"  {key}: {shown}")
    faults = ", ".join(f"{k} {v}" for k, v in m["faults"].items() if v)
    click.echo(f"  faults: {faults or 'none'}")
    if aborted:
        raise click.exceptions.Exit(EXIT_ABORTED)


def run_work(
    scenario: Any, out: Path, actual: Any, drawing: Any, target: Any, jobs: int, as_json: bool
) -> Any:
    """Run the scenario's work (a scan first where the wall is unknown; one pass, or full
    coverage) and return its result; a scan the supervisor stops writes its folder and exits 3."""
    from polishbot.sim.coverage import run_coverage
    from polishbot.sim.job import run_job

    passes = scenario.coverage.passes
    spiral = scenario.coverage.strategy == "spiral"
    result: Any
    if passes == 1 and not spiral and scenario.workpiece.drawing == "unknown":
        from polishbot.report.run_folder import write_scan_abort_folder
        from polishbot.sim.job import ScanAbortedError

        click.echo("polishbot: scanning the unknown wall first …", err=True)
        try:
            result = run_job(scenario, actual_surface=actual)
        except ScanAbortedError as exc:
            write_scan_abort_folder(out, scenario, exc.summary)
            click.echo(f"polishbot: aborted: {exc}", err=True)
            if as_json:
                click.echo(json.dumps(exc.summary, indent=2))
            raise click.exceptions.Exit(EXIT_ABORTED) from None
        for note in result.scan.notes:
            click.echo(f"polishbot: note: {note}", err=True)
    elif passes == 1 and not spiral:
        with progress_bar("simulating", None) as progress:
            result = run_job(scenario, actual_surface=actual, progress=progress, drawing=drawing)
    else:
        if scenario.workpiece.drawing == "unknown":
            from polishbot.report.run_folder import write_scan_abort_folder
            from polishbot.sim.job import ScanAbortedError, scan_workpiece, unknown_real_wall

            click.echo("polishbot: scanning the unknown wall first (once, for every pass) …", err=True)
            actual = actual or unknown_real_wall(scenario)
            try:
                drawing = scan_workpiece(scenario, actual).drawing
            except ScanAbortedError as exc:
                write_scan_abort_folder(out, scenario, exc.summary)
                click.echo(f"polishbot: aborted: {exc}", err=True)
                raise click.exceptions.Exit(EXIT_ABORTED) from None
        with progress_bar("spiral" if spiral else "passes", 1 if spiral else passes) as progress:
            result = run_coverage(
                scenario, actual_surface=actual, jobs=jobs, progress=progress, drawing=drawing, target=target
            )
    return result


def prepare_kernels(scenario: Any) -> Any:
    """Return the scenario ready to run: where ``simulation.kernels`` is "compiled", its kernels
    compiled ahead (:func:`compile_ahead`), or, where numba cannot compile polishbot's own, the
    scenario run interpreted, which one line says."""
    if scenario.simulation.kernels != "compiled":
        return scenario
    failed = compile_ahead(shares_of(scenario))
    return scenario if failed is None else interpreted(scenario, failed)


def shares_of(scenario: Any) -> tuple[str, ...]:
    """Return the kernels' shares the scenario's work runs (:mod:`polishbot.sim.warmup`): a pass on
    a known drawing the loop's and the estimator's; a scan or a coverage, all."""
    from polishbot.sim import warmup

    one_pass = scenario.coverage.passes == 1 and scenario.coverage.strategy != "spiral"
    return warmup.PASS if one_pass and scenario.workpiece.drawing != "unknown" else warmup.SHARES


def compile_ahead(shares: tuple[str, ...] | None = None) -> Exception | None:
    """Compile the kernels before the work (:mod:`polishbot.sim.warmup`): the installed plugins'
    (a plugin numba cannot compile is bad input, :class:`~polishbot.plugins.PluginError`), then,
    once for these sources, polishbot's own of ``shares`` (None: all), saying so. Return numba's
    failure to compile polishbot's own (:class:`~polishbot.kernels.CompileError`), or None."""
    from polishbot.kernels import CompileError
    from polishbot.sim import warmup

    try:
        warmup.compile_plugins()
        missing = warmup.needed(warmup.SHARES if shares is None else shares)
        if missing:
            click.echo(
                "polishbot: compiling the simulator's kernels for these sources, once"
                " (`polishbot warmup` does it ahead) …",
                err=True,
            )
            took = warmup.warm(shares=missing)
            click.echo(f"polishbot: compiled in {took:.1f} s", err=True)
    except CompileError as exc:
        return exc
    return None


def interpreted(scenario: Any, exc: Exception) -> Any:
    """Say in one line that numba could not compile (``exc``); return the scenario run
    interpreted."""
    click.echo(f"polishbot: {exc}; running interpreted instead (slower, the same results)", err=True)
    return scenario.model_copy(update={"simulation": scenario.simulation.replace(kernels="interpreted")})


def load_and_note_drawing(scenario: Any, base: Path) -> Any:
    """Return the drawing file the scenario's ``[workpiece]`` names (relative to ``base``), its
    notes echoed on stderr; None for "shell" and "unknown"."""
    from polishbot.io import load_workpiece_drawing

    loaded = load_workpiece_drawing(scenario.workpiece, base)
    for note in loaded.notes if loaded is not None else ():
        click.echo(f"polishbot: note: {note}", err=True)
    return loaded


def load_scenario(config_file: Path | None, embedded: str | None, cell: str | None = None) -> Any:
    """Return the scenario of ``--config`` or ``--scenario`` (default: the embedded job), on the
    cell preset ``cell`` (``--cell``) if given."""
    from polishbot.io import read_toml
    from polishbot.sim.job.cell import with_preset
    from polishbot.sim.job.scenario import Scenario, embedded_scenario_text

    if config_file is not None and embedded is not None:
        raise click.UsageError("give --config or --scenario, not both")
    if config_file is not None:
        doc = read_toml(config_file)
        if cell is not None:
            doc = with_preset(doc, cell)
        return Scenario.from_mapping(doc, prefix=f"{config_file}: ")
    name = embedded or "default"
    return Scenario.from_toml_text(embedded_scenario_text(name, cell), f"{name} scenario")


def check_hidden_wall(scenario: Any, config_file: Path | None) -> None:
    """Check, before any work, that the ``[deviations] features`` of an unknown drawing's hidden
    wall (the ``[shell]`` with its deviations) lie on it."""
    from polishbot.errors import ParameterError

    sh = scenario.shell
    try:
        shell = sh.path()
        scenario.deviations.check(shell.length)
    except ParameterError as exc:
        source = f"{config_file}: " if config_file is not None else ""
        raise ParameterError(f"{source}deviations.{exc.field}", exc.value, exc.rule) from None


def check_shell(scenario: Any, config_file: Path | None, drawing: Any = None) -> None:
    """Check the ``[shell]``'s thin shell against the part before any work (its thickness per
    section, its rings on the part: :func:`polishbot.sim.job.wall.shell_spec`, no solve); the
    error names the scenario's file and the key."""
    from polishbot.errors import ParameterError
    from polishbot.shell import ShellNotHeldError
    from polishbot.shell.model import check_spec_held
    from polishbot.sim.job.wall import shell_spec

    source = f"{config_file}: " if config_file is not None else ""
    try:
        spec = shell_spec(scenario, drawing)
        if spec is not None:
            check_spec_held(spec)
    except ParameterError as exc:
        raise ParameterError(f"{source}{exc.field}", exc.value, exc.rule) from None
    except ShellNotHeldError as exc:
        raise ShellNotHeldError(f"{source}{exc}") from None


def check_drawing_in_reach(
    scenario: Any, config_file: Path | None, drawing: Any = None, drawing_opt: str | None = None
) -> None:
    """Plan and check the drawing's reach before any work (:func:`polishbot.sim.job.check_workpiece`):
    the drawing (``drawing``, the path loaded from a file; None: the ``[shell]``). The real wall
    (``--actual-surface``, or the drawing with ``[deviations]``) is the world, checked only as a
    profile where it is read, and its reach found in the run. The error names the
    drawing's source: ``--drawing``, or the scenario's file and key. Without a loaded drawing,
    only a ``[shell]`` drawing is checked (files and "unknown" are checked where they are
    loaded)."""
    if drawing is None and scenario.workpiece.drawing != "shell":
        return
    from polishbot.errors import ParameterError
    from polishbot.sim.job import check_workpiece

    try:
        check_workpiece(scenario, drawing)
    except ParameterError as exc:
        if exc.field == "workpiece.drawing" and drawing_opt is not None:
            raise ParameterError(f"--drawing {drawing_opt}", exc.value, exc.rule) from None
        source = f"{config_file}: " if config_file is not None else ""
        raise ParameterError(f"{source}{exc.field}", exc.value, exc.rule) from None


def load_and_check_target(scenario: Any, config_file: Path | None, drawing: Any) -> tuple[Any, Any]:
    """Return the scenario (a target file's path made absolute, as the resolved scenario records
    it) and the ``[coverage] target`` map the file holds (None otherwise), checked against the
    meridian; and check that the spiral can remove the target (its pitch), before any work.
    Errors name the scenario's file and the key."""
    from polishbot.errors import ParameterError
    from polishbot.sim.coverage.target import coverage_target

    cov = scenario.coverage
    source = f"{config_file}: " if config_file is not None else ""
    target = None
    if cov.target_is_file:
        from polishbot.io import load_scenario_target

        base = config_file.parent if config_file is not None else Path.cwd()
        file = Path(cov.target) if Path(cov.target).is_absolute() else base / cov.target
        if not file.is_file():
            raise ParameterError(f"{source}coverage.target", cov.target, f"no such file ({file.resolve()})")
        target = load_scenario_target(scenario, file, drawing)
        off = target.off_surface
        if off is not None:
            click.echo(
                f"polishbot: note: {file}: {off['points_off_surface']} of {off['points']} points lie "
                f"more than {off['offset_max_mm']:g} mm off the drawing's surface (the farthest, line "
                f"{off['farthest_line']}, {off['farthest_mm']:.4g} mm); they are left out",
                err=True,
            )
        scenario = scenario.model_copy(update={"coverage": cov.replace(target=str(file.resolve()))})
    if cov.strategy == "spiral":
        from polishbot.sim.coverage.spiral import check_spiral_size, spiral_pitch
        from polishbot.sim.job.job import drawing_path

        try:
            aim = coverage_target(scenario, target)
            spiral_pitch(scenario, aim)
            if scenario.workpiece.drawing != "unknown" and (aim is None or aim.source == "uniform"):
                # (a known drawing at one pitch: the spiral's length; a map's pitch follows it)
                check_spiral_size(scenario, drawing_path(scenario, drawing), aim)
        except ParameterError as exc:
            raise ParameterError(f"{source}{exc.field}", exc.value, exc.rule) from None
    return scenario, target


@click.group()
def scenario() -> None:
    """The embedded scenarios: list them, or print one to start your own from."""


@scenario.command("list")
def scenario_list() -> None:
    """List the embedded scenarios."""
    from polishbot.sim.job.scenario import embedded_scenario_text

    for name in EMBEDDED:
        first = embedded_scenario_text(name).splitlines()[0].lstrip("# ")
        click.echo(f"{name:<15} {first}")


@scenario.command("cell")
@click.argument("name", type=click.Choice(PRESETS), metavar="NAME")
def scenario_cell(name: str) -> None:
    """Print the cell preset NAME (ideal, lab or industrial): its keys, each with its source."""
    from polishbot.sim.job.cell import preset_text

    click.echo(preset_text(name), nl=False)


@scenario.command("show")
@click.argument("name", type=click.Choice(EMBEDDED), metavar="NAME")
def scenario_show(name: str) -> None:
    """Print the embedded scenario NAME (TOML, every key commented with its unit)."""
    from polishbot.sim.job.scenario import embedded_scenario_text

    click.echo(embedded_scenario_text(name), nl=False)
