"""Command-line interface: parses arguments and calls the library.

Every command is registered by :func:`command`, which gives it ``--quiet`` and
``--verbose`` (held by :data:`launchtool.outputs.terminal.terminal`, through which every
command prints) and clean help; the app (:class:`_App`) turns every error into one line and
the exit status of :class:`launchtool.errors.ExitStatus`.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

import launchtool.interruption as interruption
from launchtool.errors import ExitStatus, InputError, ResultError
from launchtool.outputs.atomic import OutputError
from launchtool.outputs.terminal import ITERATION_COLUMNS, Verbosity, terminal


def _one_line_usage_error(error: Exception) -> bool:
    """A click usage error (a bad option or argument: exit status 2) becomes one line.
    Recognised by click's exception interface, which typer re-implements across versions."""
    if getattr(error, "exit_code", None) != ExitStatus.BAD_INPUT or not hasattr(
            error, "format_message"):
        return False
    command = getattr(getattr(error, "ctx", None), "command_path", "launchtool")
    terminal.error(f"{error.format_message()} (see {command} -h)")
    return True


class _App(TyperGroup):
    """The command group: each error of a command is one line on stderr with its exit
    status (the README's table), whichever command raised it."""

    def make_context(self, info_name: str | None, args: list[str], *rest: Any,
                     **kwargs: Any) -> Any:
        """Parse the group's own options; a usage error is one line (no arguments at all
        still show the help)."""
        given = bool(args)
        try:
            return super().make_context(info_name, args, *rest, **kwargs)
        except Exception as error:
            if given and _one_line_usage_error(error):
                raise typer.Exit(ExitStatus.BAD_INPUT) from None
            raise

    def invoke(self, ctx: Any) -> Any:
        """Run the command; its errors become one line and an exit status."""
        try:
            return super().invoke(ctx)
        except InputError as error:
            terminal.error(error.one_line())
            raise typer.Exit(ExitStatus.BAD_INPUT) from None
        except ResultError as error:  # its reports are written
            terminal.error(str(error))
            raise typer.Exit(ExitStatus.NO_RESULT) from None
        except OutputError as error:  # a write failed: its temporary file is already removed
            terminal.error(error.one_line())
            raise typer.Exit(ExitStatus.WRITE_FAILED) from None
        except typer.Exit:
            raise
        except Exception as error:
            if _one_line_usage_error(error):
                raise typer.Exit(ExitStatus.BAD_INPUT) from None
            stop = interruption.signal_in(error)
            if stop is None:
                raise
            terminal.error(f"interrupted ({stop})")  # no result to keep
            raise typer.Exit(ExitStatus.INTERRUPTED) from None


class _Command(TyperCommand):
    """A command whose usage line and help name each argument by its metavar
    (``MISSION.yaml``), without typer's ``{MISSION}`` and ``<path>`` placeholders (the
    options' metavars are given where they are declared)."""

    @staticmethod
    def _arguments(ctx: Any, command: TyperCommand) -> list[Any]:
        return [p for p in command.get_params(ctx) if p.param_type_name == "argument"]

    @staticmethod
    def _name(argument: Any) -> str:
        name = argument.metavar or argument.name.upper()
        return name if argument.required else f"[{name}]"

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        """``[OPTIONS] MISSION.yaml``."""
        pieces = [self.options_metavar] if self.options_metavar else []
        return pieces + [self._name(a) for a in self._arguments(ctx, self)]

    def format_options(self, ctx: Any, formatter: Any) -> None:
        """The arguments by name and help, then typer's option list."""
        rows = [(self._name(a), a.help or "") for a in self._arguments(ctx, self)]
        if rows:
            with formatter.section("Arguments"):
                formatter.write_dl(rows)
        options = [p.get_help_record(ctx) for p in self.get_params(ctx)
                   if p.param_type_name == "option"]
        with formatter.section("Options"):
            formatter.write_dl([row for row in options if row is not None])


app = typer.Typer(
    cls=_App,
    add_completion=True,  # --install-completion / --show-completion for the user's shell
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain click help: no <bool> placeholders
    help="Launch-vehicle ascent planning: 3DOF, enhanced 3DOF and 6DOF trajectories.",
)

MissionArg = Annotated[Path, typer.Argument(metavar="MISSION.yaml", help="Mission YAML file",
                                            show_default=False)]
FolderOption = Annotated[Path | None, typer.Option(metavar="DIR", help="Output folder")]
ResumeOption = Annotated[bool, typer.Option("--resume", help="Finish an interrupted run")]
ForceOption = Annotated[bool, typer.Option(
    "--force", help="Replace existing files that are not recognisably launchtool outputs "
    "(never an input, a link, a folder or a device)")]
QuietOption = Annotated[bool, typer.Option(
    "--quiet", "-q", help="Print only errors and the final one-line result")]
VerboseOption = Annotated[bool, typer.Option(
    "--verbose", "-v", help="Print more: per-phase, per-constraint and per-model lines")]
OPTIMISABLE_MODELS = ("3dof", "enhanced")
SIMULATION_MODELS = ("3dof", "enhanced", "6dof")


_HELD_LOCKS: list[Any] = []  # the running command's output-folder lock (_hold)


def command(function: Callable[..., None], group: typer.Typer | None = None,
            name: str | None = None) -> Callable[..., None]:
    """Register ``function`` as a command of the app (or of its sub-command ``group``, as
    ``name``), with ``--quiet`` and ``--verbose`` (the terminal's verbosity while it runs)
    and the clean help of :class:`_Command`."""

    @functools.wraps(function)
    def run(*args: Any, quiet: bool = False, verbose: bool = False, **kwargs: Any) -> None:
        if quiet and verbose:
            raise InputError(None, "--quiet/--verbose", "give one of them, not both")
        terminal.begin(Verbosity.QUIET if quiet else
                       Verbosity.VERBOSE if verbose else Verbosity.NORMAL)
        try:
            function(*args, **kwargs)
        finally:
            while _HELD_LOCKS:  # the command's output-folder lock (_hold)
                _HELD_LOCKS.pop().__exit__(None, None, None)
            terminal.end()

    signature = inspect.signature(function, eval_str=True)
    added = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=False,
                               annotation=kind)
             for name, kind in (("quiet", QuietOption), ("verbose", VerboseOption))]
    run.__signature__ = signature.replace(  # type: ignore[attr-defined]
        parameters=[*signature.parameters.values(), *added])
    return (group or app).command(name, cls=_Command)(run)


def _show_version(value: bool) -> None:
    if value:
        from launchtool import __version__

        typer.echo(f"launchtool {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_show_version, is_eager=True,
        help="Print the version and exit")] = False) -> None:
    """Launch-vehicle ascent planning: 3DOF, enhanced 3DOF and 6DOF trajectories."""


def _check_model(model: str, models: tuple[str, ...], verb: str) -> None:
    if model not in models:
        raise InputError(None, "--model", f"{verb} model {model!r} (available: "
                         f"{', '.join(models)})")


def default_output(mission_name: str, filename: str) -> Path:
    """Default location of an output: ``out/<mission name>/<filename>``."""
    return Path("out") / mission_name / filename


@command
def simulate(
    mission: MissionArg,
    model: Annotated[str, typer.Option(metavar="3dof|enhanced|6dof",
                                       help="Simulation model")] = "3dof",
    steering: Annotated[Path | None, typer.Option(
        metavar="STEERING.yaml", help="Steering YAML overriding the mission's")] = None,
    out: Annotated[Path | None, typer.Option(
        metavar="FILE.h5|DIR",
        help="HDF5 output file, or an existing folder (then DIR/simulate.h5)")] = None,
    force: ForceOption = False,
) -> None:
    """Fly a mission and write its time histories to HDF5."""
    from launchtool.config.files import load_mission
    from launchtool.outputs.hdf5 import write_trajectories
    from launchtool.outputs.manifest import check_steering_source
    from launchtool.outputs.safety import (
        SIMULATE_FILE,
        check_output_target,
        mission_inputs,
        output_file,
        probe_folder,
        remove_stale_temporaries,
    )
    from launchtool.outputs.summary import describe, headline, phase_lines, residual_text
    from launchtool.simulation.problem import compile_mission
    from launchtool.simulation.results import Status
    from launchtool.simulation.run import attitude_command_history, fly
    from launchtool.winds.references import read_model_profile

    _check_model(model, SIMULATION_MODELS, "unknown")
    terminal.watch_compilation(cores=2 if model == "6dof" else 1)  # 6dof flies enhanced too
    loaded = load_mission(mission, steering, models=read_model_profile)
    path = (output_file(out, SIMULATE_FILE) if out is not None
            else default_output(loaded.mission.name, SIMULATE_FILE))
    check_output_target(path, mission_inputs(loaded, steering), force, kind="hdf5")
    if steering is not None:
        check_steering_source(steering)
    command = None
    if model == "6dof":
        # The 6DOF flies the commanded attitude that the steering produces in the enhanced
        # 3DOF (the planners' procedure; docs/6dof.md).
        enhanced = fly(*compile_mission(loaded, model="enhanced"), model="enhanced")
        command = attitude_command_history(enhanced)
    problem, info = compile_mission(loaded, model=model, command=command)
    probe_folder(path.parent, path)  # before the flight: an unwritable folder fails now
    remove_stale_temporaries(path.parent, path.name)
    trajectory = fly(problem, info, model=model)
    # First: a failed write still shows the result.
    terminal.result(headline(trajectory), describe(trajectory))
    for line in phase_lines(trajectory):
        terminal.detail(line)
    write_trajectories(path, {"trajectory": trajectory})
    terminal.say(f"  wrote {path}")
    if trajectory.status == Status.DIVERGED:
        raise ResultError("trajectory diverged")
    if info.mission.target is not None and not trajectory.status.cut_off:
        raise ResultError(f"trajectory did not reach insertion: {trajectory.status}")
    if info.mission.target is not None:
        from launchtool.simulation.targets import trajectory_residuals

        missed = [r for r in trajectory_residuals(trajectory) if not r.satisfied]
        if missed and trajectory.status == Status.SUBORBITAL:
            raise ResultError("cut off short of orbit (suborbital), the target missed: "
                              + "; ".join(residual_text(r) for r in missed))
        if missed:
            raise ResultError("inserted, but the target was missed: "
                              + "; ".join(residual_text(r) for r in missed))


@command
def optimize(
    mission: MissionArg,
    model: Annotated[str, typer.Option(metavar="3dof|enhanced", help="Model to optimise")] = "3dof",
    out: FolderOption = None,
    starts: Annotated[int | None, typer.Option(
        metavar="N", min=1, max=64, help="Local solves: the mission's values, then the best "
        "points of a scan of the bounds; the best converged optimum wins (default: the "
        "mission's optimization.optimizer.starts)")] = None,
    force: ForceOption = False,
) -> None:
    """Shape the steering by NLP to maximise the propellant margin at insertion."""
    from launchtool.config.files import load_mission
    from launchtool.optimize.report import objective_attributes, plain_comparison, write_reports
    from launchtool.optimize.reserve import held_reserve
    from launchtool.optimize.run import run_optimize
    from launchtool.outputs.hdf5 import write_trajectories
    from launchtool.outputs.manifest import FolderRun
    from launchtool.outputs.safety import check_output_folder, mission_inputs, run_files
    from launchtool.outputs.summary import residual_text
    from launchtool.winds.references import read_model_profile

    _check_model(model, OPTIMISABLE_MODELS, "cannot optimise")
    terminal.watch_compilation(cores=1)
    loaded = load_mission(mission, models=read_model_profile)
    name = loaded.mission.name
    out_dir = out or default_output(name, "optimize")
    inputs = mission_inputs(loaded)
    reserve = held_reserve(loaded.mission, mission)  # a bad report: refused before work
    if reserve is not None and reserve.report is not None:
        inputs[reserve.report] = "dispersions report"
    _hold(out_dir, "optimize")
    check_output_folder(out_dir, run_files("optimize", model=model), inputs, force)
    terminal.progress(f"optimising {name} ({model}): {ITERATION_COLUMNS}")
    with FolderRun(out_dir, "optimize", inputs, {"model": model, "starts": starts}):
        with interruption.graceful():  # Ctrl-C: stop at an iteration, keep the point
            outcome = run_optimize(loaded, out_dir, model=model,
                                   progress=terminal.iterations(), starts=starts,
                                   log=terminal.progress)
        extra_json, extra_markdown = {}, ""
        if model != "3dof":
            # The enhanced optimum beside the plain 3DOF's (the paper's comparison).
            terminal.progress(f"optimising the plain 3DOF for comparison: {ITERATION_COLUMNS}")
            plain = run_optimize(loaded, out_dir / "plain_3dof", model="3dof",
                                 progress=terminal.iterations(), starts=starts)
            extra_json, extra_markdown = plain_comparison(outcome, plain)
        # The steering (run_optimize) and the reports before the HDF5: a failed HDF5 write
        # loses only the HDF5.
        document = write_reports(outcome, out_dir, extra_markdown, extra_json)
        write_trajectories(out_dir / "trajectory.h5", {"trajectory": outcome.final},
                           objective_attributes(outcome))
    margin = document["propellant_margin_kg"]
    initial = document["initial_propellant_margin_kg"]
    solved = (f"propellant margin {'n/a' if margin is None else round(margin, 1)} kg "
              f"(initial guess {'n/a' if initial is None else round(initial, 1)} kg)")
    if outcome.reserve is not None:
        payload = document["payload_mass_kg"]
        solved = (f"payload {'n/a' if payload is None else round(payload, 1)} kg with "
                  f"the reserve {outcome.reserve.kg:.1f} kg held")
    terminal.result(
        f"{'converged' if outcome.converged else 'NOT converged'}: {solved}, "
        f"{document['iterations']} iterations, {document['function_evaluations']} "
        f"trajectories, {document['wall_s']:.2f} s"
    )
    for residual in outcome.residuals:
        terminal.detail(f"  {'ok' if residual.satisfied else 'MISSED':6} {residual_text(residual)}")
    for binding, value in zip(outcome.bindings, outcome.result.x, strict=True):
        terminal.detail(f"  variable {binding.variable.name} = {value:.6g}")
    terminal.say(f"  report: {out_dir / 'report.md'}")
    terminal.say(f"  steering: {outcome.steering_path}  trajectory: {out_dir / 'trajectory.h5'}")
    if outcome.result.interrupted:
        terminal.error(f"{document['optimizer_message']}; the last point is written to "
                       f"{outcome.steering_path} (not converged)")
        raise typer.Exit(ExitStatus.INTERRUPTED)
    if not outcome.converged:
        failed = [r.name for r in outcome.residuals if not r.satisfied]
        raise ResultError(f"optimisation did not converge ({document['optimizer_message']}; "
                          f"status {document['status']}; unmet: {', '.join(failed) or 'none'})")


@command
def compare(
    mission: MissionArg,
    steering: Annotated[Path | None, typer.Option(
        metavar="STEERING.yaml",
        help="Steering YAML to compare (default: optimise the plain 3DOF first)")] = None,
    out: FolderOption = None,
    force: ForceOption = False,
) -> None:
    """Fly one steering in 3dof, enhanced and 6dof; report the 3DOF-to-6DOF margin component."""
    from launchtool.compare.report import write_compare_reports
    from launchtool.compare.run import run_compare
    from launchtool.config.files import load_mission
    from launchtool.outputs.hdf5 import write_trajectories
    from launchtool.outputs.manifest import FolderRun, check_steering_source
    from launchtool.outputs.plots import comparison_plots
    from launchtool.outputs.safety import check_output_folder, mission_inputs, run_files
    from launchtool.winds.references import read_model_profile

    terminal.watch_compilation(cores=2)  # the point-mass core and the 6DOF's
    loaded = load_mission(mission, steering, models=read_model_profile)
    out_dir = out or default_output(loaded.mission.name, "compare")
    inputs = mission_inputs(loaded, steering)
    _hold(out_dir, "compare")
    check_output_folder(out_dir, run_files("compare", steering_given=steering is not None),
                        inputs, force)
    if steering is not None:
        check_steering_source(steering)
    terminal.progress(f"comparing {loaded.mission.name} in 3dof, enhanced and 6dof; each "
                      f"optimisation shows {ITERATION_COLUMNS}")
    with FolderRun(out_dir, "compare", inputs, {"steering_given": steering is not None}):
        outcome = run_compare(mission, out_dir, steering, progress=terminal.iterations(),
                              say=terminal.progress, models=read_model_profile)
        trajectories = {model: run.trajectory for model, run in outcome.runs.items()}
        # The reports before the large HDF5: a failed HDF5 write loses only the HDF5.
        document = write_compare_reports(outcome, out_dir)
        write_trajectories(out_dir / "compare.h5", trajectories)
        comparison_plots(trajectories, outcome.window_s, out_dir)

    def signed(value: float | None) -> str:
        return "n/a" if value is None else f"{value:+.1f}"

    def pair(block: dict[str, float | None], unit: str) -> str:
        return ", ".join(f"{key.split('_vs_')[0]} "
                         f"{'n/a' if value is None else f'{value:.3f}'} {unit}"
                         for key, value in block.items())

    lines = []
    for model, values in document["models"].items():
        margin = values["propellant_margin_kg"]
        lines.append(f"{model:>9}: {values['status']}, propellant margin "
                     f"{'n/a' if margin is None else f'{margin:.1f}'} kg"
                     f"{'' if values['converged'] else ' (NOT converged)'}")
    component = document["margin_component_kg"]
    component_line = (f"margin component: 3dof-6dof {signed(component['3dof_vs_6dof'])} kg, "
                      f"enhanced-6dof {signed(component['enhanced_vs_6dof'])} kg")
    metrics = document["first_stage"]
    verdict = {True: "met", False: "NOT met", None: "no verdict"}[document["claim_met"]]
    verdict_line = f"paper's claim: {verdict} ({document['claim_reason']})"
    lines += [component_line,
              f"first-stage attitude RMS vs 6dof: {pair(metrics['attitude_rms_deg'], 'deg')}",
              f"  report: {out_dir / 'compare.md'}", verdict_line]
    terminal.result(f"{component_line}; {verdict_line}", "\n".join(lines))
    terminal.detail(f"first-stage alpha RMS vs 6dof: {pair(metrics['alpha_rms_deg'], 'deg')}; "
                    f"largest alpha difference: {pair(metrics['max_abs_alpha_deg'], 'deg')}")
    for model, values in document["models"].items():
        terminal.detail(f"  {model} upper stage: {values['upper_stage_optimizer_message']}")
    if document["claim_met"] is None:
        terminal.error(document["claim_reason"], red=True)
        raise typer.Exit(ExitStatus.NO_RESULT)


def _resumable_folder_run(out_dir: Path, command: str, roles, input_hash: str,
                          run: Callable[[Callable], Any], write: Callable[[Any, Path], dict],
                          kept: str, chunks: str) -> dict:
    """A resumable folder command's run and writes inside its FolderRun (manifest, lock),
    with a progress bar: the document written. A failed write says what is ``kept``; a
    signal stops the run with the finished ``chunks`` kept for --resume (exit 130)."""
    from launchtool.outputs.manifest import FolderRun

    bar = _SampleProgress()
    try:
        with FolderRun(out_dir, command, roles, input_hash=input_hash):
            result = run(bar.update)
            bar.stop()
            try:
                return write(result, out_dir)
            except OutputError as error:
                error.problem += f"; {kept}"
                raise
    except interruption.SignalStopError as stop:
        bar.stop()
        terminal.error(f"interrupted ({stop}); the finished {chunks} are kept in "
                       f"{out_dir / '.chunks'}: run the same command with --resume to finish")
        raise typer.Exit(ExitStatus.INTERRUPTED) from None
    finally:
        bar.stop()


def _hold(folder: Path, command: str) -> None:
    """Take the lock of the command's output folder until the command ends (``command``
    releases it), before the folder's previous state is read: one writer per folder
    (outputs/folder_lock.py). The library's FolderRun takes it again around the writes
    (re-entrant)."""
    from launchtool.outputs.folder_lock import folder_lock

    lock = folder_lock(folder, command, notice=terminal.progress)
    lock.__enter__()
    _HELD_LOCKS.append(lock)


@command
def dispersions(
    mission: MissionArg,
    dispersions_file: Annotated[Path | None, typer.Option(
        "--dispersions", metavar="DISPERSIONS.yaml",
        help="Dispersion YAML (default: the mission's dispersions block)")] = None,
    samples: Annotated[int | None, typer.Option(
        metavar="N", min=1, help="Samples (default: the file's, else 2000)")] = None,
    seed: Annotated[int | None, typer.Option(
        metavar="S", min=0, help="Seed (default: the file's, else 0)")] = None,
    model: Annotated[str, typer.Option(metavar="3dof|enhanced", help="Model flown")] = "3dof",
    steering: Annotated[Path | None, typer.Option(
        metavar="STEERING.yaml",
        help="Steering YAML to disperse (default: optimise the mission first)")] = None,
    procedure: Annotated[str | None, typer.Option(
        metavar="flight_day|guided|retarget|open_loop",
        help="How each sample is flown (default: flight_day when the set has a flight_day "
        "block, else guided when the upper stages can be guided, else open_loop)")] = None,
    mode: Annotated[str | None, typer.Option(hidden=True, help="Old name of --procedure")
                    ] = None,
    sampling: Annotated[str, typer.Option(metavar="random|lhs|sobol",
                                          help="Design of the draws")] = "random",
    workers: Annotated[int | None, typer.Option(
        metavar="K", min=1, help="Worker processes (default: all cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(
        metavar="ADDRESS|local:N", help="Fly on a Dask cluster: a scheduler's address "
        "(tcp://host:8786), or local:N for N local workers (pip install "
        "'launchtool[cluster]')")] = None,
    histories: Annotated[bool, typer.Option(
        "--histories", help="Keep every sample's decimated history in dispersions.h5")
    ] = False,
    out: FolderOption = None,
    resume: ResumeOption = False,
    only: Annotated[int | None, typer.Option(
        metavar="I", min=0, help="Fly sample I alone and write its history")] = None,
    force: ForceOption = False,
) -> None:
    """Monte Carlo dispersion set: margin statistics, flight performance reserve, placards."""
    from launchtool.dispersions.inputs import load_inputs
    from launchtool.dispersions.report import sample_summary, terminal_summary
    from launchtool.dispersions.run import check_options, run_dispersions, run_hash, run_settings
    from launchtool.dispersions.writer import write_report
    from launchtool.outputs.hdf5 import write_trajectories
    from launchtool.outputs.manifest import FolderRun, check_steering_source
    from launchtool.outputs.safety import SCRATCH_FOLDERS, check_output_folder, run_files

    if mode is not None and procedure is not None and mode != procedure:
        raise InputError(None, "--mode", f"is the old name of --procedure: give one ({mode!r} "
                         f"against {procedure!r})")
    procedure = procedure or mode
    check_options(procedure, sampling, model, scheduler, workers)
    terminal.watch_compilation(cores=1)
    inputs = load_inputs(mission, steering, dispersions_file)  # every input file, read once
    settings = run_settings(inputs, samples=samples, seed=seed, model=model,
                            procedure=procedure, sampling=sampling, histories=histories)
    out_dir = out or default_output(inputs.loaded.mission.name, "dispersions")
    roles = inputs.roles()
    _hold(out_dir, "dispersions")
    check_output_folder(out_dir, run_files("dispersions", steering_given=steering is not None,
                                           only=only),
                        roles, force, SCRATCH_FOLDERS["dispersions"])
    if steering is not None:
        check_steering_source(steering, inputs.files.data(steering))
    bar = _SampleProgress()
    try:
        # --only adds a file to a finished run's folder: its manifest stays. The manifest's
        # input hash is the samples' own (dispersions.h5's), over the bytes read above.
        with FolderRun(out_dir, "dispersions", roles, manifest=only is None,
                       input_hash=run_hash(inputs, settings)):
            run = run_dispersions(inputs, settings, out_dir, workers=workers, resume=resume,
                                  only=only, scheduler=scheduler,
                                  progress=None if only is not None else bar.update,
                                  log=terminal.progress)
            bar.stop()
            if only is not None:
                assert run.only_flight is not None
                path = out_dir / f"sample_{only}.h5"
                write_trajectories(path, {"trajectory": run.only_flight})
                summary = sample_summary(only, run.table, path)
            else:
                try:
                    document = write_report(run, out_dir)
                except OutputError as error:
                    error.problem += "; the samples are kept: --resume writes the report"
                    raise
                shutil.rmtree(out_dir / ".chunks", ignore_errors=True)
                summary = terminal_summary(document, out_dir)
    except interruption.SignalStopError as stop:
        bar.stop()
        terminal.error(f"interrupted ({stop}); the finished chunks are kept in "
                       f"{out_dir / '.chunks'}: run the same command with --resume to finish")
        raise typer.Exit(ExitStatus.INTERRUPTED) from None
    finally:
        bar.stop()
    terminal.result(summary.headline, "\n".join(summary.lines))
    for line in summary.details:
        terminal.detail(line)


@command
def availability(
    mission: MissionArg,
    months: Annotated[str, typer.Option(
        metavar="A-B|M,N", help="Months drawn: 1-12, 1,7, 6-8 or a mix (default: 1-12)")
    ] = "1-12",
    samples: Annotated[int | None, typer.Option(
        metavar="N", min=1, help="Measured winds drawn a month (default: 200)")] = None,
    wind: Annotated[Path | None, typer.Option(
        metavar="MODEL.h5", help="Monthly wind model to draw from, as `winds fit` writes it "
        "(default: the set's wind.model)")] = None,
    seed: Annotated[int | None, typer.Option(
        metavar="S", min=0, help="Seed (default: the set's, else 0)")] = None,
    steering: Annotated[Path | None, typer.Option(
        metavar="STEERING.yaml",
        help="The plan, the designs' warm start (default: optimise the mission first)")
    ] = None,
    dispersions_file: Annotated[Path | None, typer.Option(
        "--dispersions", metavar="DISPERSIONS.yaml",
        help="Dispersion YAML whose flight_day settings design each day (default: the "
        "mission's dispersions block)")] = None,
    workers: Annotated[int | None, typer.Option(
        metavar="K", min=1, help="Worker processes (default: all cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(
        metavar="ADDRESS|local:N", help="Design on a Dask cluster: a scheduler's address "
        "(tcp://host:8786), or local:N for N local workers")] = None,
    out: FolderOption = None,
    resume: ResumeOption = False,
    force: ForceOption = False,
) -> None:
    """Launch availability by month: the day's design in each of a month's measured winds."""
    from launchtool.dispersions.availability import (
        availability_hash,
        availability_settings,
        load_availability_inputs,
        parse_months,
        run_availability,
    )
    from launchtool.dispersions.availability_report import terminal_summary, write_availability
    from launchtool.dispersions.executor import check_executor
    from launchtool.outputs.manifest import check_steering_source
    from launchtool.outputs.safety import SCRATCH_FOLDERS, check_output_folder, run_files

    chosen = parse_months(months)
    check_executor(scheduler, workers)
    terminal.watch_compilation(cores=1)
    inputs = load_availability_inputs(mission, steering, dispersions_file, wind, chosen)
    settings = availability_settings(inputs, samples=samples, seed=seed)
    out_dir = out or default_output(inputs.dispersion.loaded.mission.name, "availability")
    roles = inputs.roles()
    _hold(out_dir, "availability")
    check_output_folder(out_dir, run_files("availability", steering_given=steering is not None),
                        roles, force, SCRATCH_FOLDERS["availability"])
    if steering is not None:
        check_steering_source(steering, inputs.dispersion.files.data(steering))
    document = _resumable_folder_run(
        out_dir, "availability", roles, availability_hash(inputs, settings),
        lambda progress: run_availability(inputs, settings, out_dir, workers=workers,
                                          resume=resume, scheduler=scheduler,
                                          progress=progress, log=terminal.progress),
        write_availability, kept="the draws are kept: --resume writes the report",
        chunks="chunks")
    summary = terminal_summary(document, out_dir)
    terminal.result(summary.headline, "\n".join(summary.lines))


@command
def performance(
    mission: MissionArg,
    altitude_km: Annotated[str | None, typer.Option(
        metavar="START:STOP:STEP|A,B", help="Circular-orbit altitudes (km): a range with both "
        "ends, 150:600:50, or a list (default: the mission's target altitude)")] = None,
    inclination_deg: Annotated[str | None, typer.Option(
        metavar="A,B|START:STOP:STEP", help="Inclinations (deg), each at or above the site's "
        "latitude; the launch azimuth follows (default: the mission's launch azimuth)")
    ] = None,
    reserve_kg: Annotated[float | None, typer.Option(
        metavar="R", help="Propellant margin held at insertion (kg)")] = None,
    reserve_from: Annotated[Path | None, typer.Option(
        metavar="REPORT.json", help="Hold the flight performance reserve of a dispersions "
        "report.json")] = None,
    model: Annotated[str, typer.Option(metavar="3dof|enhanced",
                                       help="Model to optimise each point in")] = "3dof",
    workers: Annotated[int | None, typer.Option(
        metavar="K", min=1, help="Worker processes (default: all cores, one per line)")
    ] = None,
    scheduler: Annotated[str | None, typer.Option(
        metavar="ADDRESS|local:N", help="Solve on a Dask cluster: a scheduler's address "
        "(tcp://host:8786), or local:N for N local workers")] = None,
    out: FolderOption = None,
    resume: ResumeOption = False,
    force: ForceOption = False,
) -> None:
    """Payload against orbit altitude and inclination, the reserve held at insertion."""
    from launchtool.dispersions.executor import check_executor
    from launchtool.outputs.manifest import check_steering_source
    from launchtool.outputs.safety import SCRATCH_FOLDERS, check_output_folder, run_files
    from launchtool.performance.report import terminal_summary, write_performance
    from launchtool.performance.sweep import (
        load_performance_inputs,
        performance_hash,
        performance_settings,
        run_performance,
    )

    _check_model(model, OPTIMISABLE_MODELS, "cannot optimise")
    check_executor(scheduler, workers)
    terminal.watch_compilation(cores=1)
    inputs = load_performance_inputs(mission, reserve_kg, reserve_from)
    settings = performance_settings(inputs, altitude_km, inclination_deg, model)
    out_dir = out or default_output(inputs.loaded.mission.name, "performance")
    roles = inputs.roles()
    _hold(out_dir, "performance")
    check_output_folder(out_dir, run_files("performance"), roles, force,
                        SCRATCH_FOLDERS["performance"])
    if reserve_from is not None:  # a report its run folder does not vouch for is refused
        check_steering_source(reserve_from, inputs.files.data(reserve_from))
    document = _resumable_folder_run(
        out_dir, "performance", roles, performance_hash(inputs, settings),
        lambda progress: run_performance(inputs, settings, out_dir, workers=workers,
                                         resume=resume, scheduler=scheduler,
                                         progress=progress, log=terminal.progress),
        write_performance, kept="the points are kept: --resume writes the files",
        chunks="lines")
    summary = terminal_summary(document, out_dir)
    terminal.result(summary.headline, "\n".join(summary.lines))
    if not document["points_converged"]:
        raise ResultError(f"none of the {len(document['points'])} points converged (each is "
                          "marked in the table with the optimiser's message)")


PROGRESS_REFRESH_PER_S = 4  # the samples' bar on a terminal: redraws a second


class _SampleProgress:
    """The samples' progress bar: done of total, samples/s of this run's flights, ETA."""

    def __init__(self) -> None:
        import time

        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        self._clock = time.perf_counter
        # The bar is redrawn by a thread of its own only on a terminal (where it is seen),
        # PROGRESS_REFRESH_PER_S times a second; elsewhere (a log, a pipe) it is drawn once,
        # as it stops. Each redraw is CPU taken from the workers flying on the same cores
        # (a 2-worker open-loop run: ~30 ms of this process's CPU at rich's 10 a second).
        console = terminal.console
        self._bar = Progress(TextColumn("samples"), BarColumn(), MofNCompleteColumn(),
                             TextColumn("{task.fields[rate]}"), TimeRemainingColumn(),
                             console=console, transient=False, disable=terminal.quiet,
                             auto_refresh=console.is_terminal,
                             refresh_per_second=PROGRESS_REFRESH_PER_S)
        self._task = self._bar.add_task("samples", total=None, rate="")
        self._start = 0.0

    def update(self, done: int, total: int, flown: int) -> None:
        """``done`` of ``total`` samples, ``flown`` of them by this run."""
        if flown == 0:
            self._start = self._clock()
            self._bar.start()
        elapsed = self._clock() - self._start
        rate = f"{flown / elapsed:.1f} samples/s" if flown and elapsed > 0 else ""
        self._bar.update(self._task, completed=done, total=total, rate=rate)

    def stop(self) -> None:
        """Leave the bar as it stands."""
        self._bar.stop()


@command
def validate(mission: MissionArg) -> None:
    """Check a mission and the files it names (its dispersion set's too), then exit."""
    from launchtool.simulation.run import prepare
    from launchtool.winds.references import read_model_profile

    _, info, loaded = prepare(mission, models=read_model_profile)
    wind = loaded.wind.source if loaded.wind_path is not None else "calm"
    if loaded.wind.headline:  # the file's own words: a synthetic profile says so
        wind += f" ({loaded.wind.headline})"
    dispersed, columns = "", []
    if loaded.mission.dispersions is not None:
        from launchtool.dispersions.inputs import check_set, load_inputs

        inputs = load_inputs(mission, None, None)
        columns = [item.column for item in check_set(inputs)]
        winds = (inputs.wind_model.path if inputs.wind_model is not None else
                 inputs.wind_set.folder if inputs.wind_set is not None else None)
        dispersed = (f"; dispersions: {len(columns)} inputs"
                     + (f", sample winds from {winds}" if winds is not None else "")
                     + (f", plan wind {inputs.plan_wind.profile.source}"
                        if inputs.plan_wind is not None else ""))
    terminal.result(f"{mission}: ok (vehicle {loaded.vehicle.name}, {len(info.phase_names)} "
                    f"phases, wind {wind}{dispersed})")
    terminal.detail(f"  vehicle file {loaded.vehicle_path}")
    terminal.detail(f"  phases: {', '.join(info.phase_names)}")
    if columns:
        terminal.detail(f"  dispersed: {', '.join(columns)}")


@command
def schema(
    out: Annotated[Path, typer.Option(metavar="DIR",
                                      help="Folder for the JSON Schema files")] = Path("schema"),
) -> None:
    """Write the JSON Schema of mission, vehicle, wind, steering and dispersion files."""
    from launchtool.config.dispersions import DispersionSet
    from launchtool.config.files import SteeringFile
    from launchtool.config.mission import Mission
    from launchtool.config.vehicle import Vehicle
    from launchtool.config.wind import WindFile
    from launchtool.outputs.atomic import write_text_atomic

    written = []
    for name, model in (
        ("mission", Mission),
        ("vehicle", Vehicle),
        ("wind", WindFile),
        ("steering", SteeringFile),
        ("dispersions", DispersionSet),
    ):
        path = out / f"{name}.schema.json"
        write_text_atomic(path, json.dumps(model.model_json_schema(), indent=2) + "\n")
        written.append(f"wrote {path}")
    terminal.result(f"wrote {len(written)} JSON Schema files to {out}", "\n".join(written))


# --- launchtool winds: measured soundings and the monthly vector-wind model -------------

winds_app = typer.Typer(
    cls=_App, no_args_is_help=True, rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
    help="Real winds: soundings into wind sets, the monthly vector-wind model (fit, "
    "sample) and the statistics of a set or a model (docs/winds.md).")
app.add_typer(winds_app, name="winds")


def _winds_command(name: str) -> Callable[[Callable[..., None]], Callable[..., None]]:
    return functools.partial(command, group=winds_app, name=name)


MonthOption = Annotated[str, typer.Option(metavar="M", help="Calendar month, 1-12")]
SetOut = Annotated[Path, typer.Option(metavar="SET/", help="Wind set folder to write (new, "
                                      "empty, or a set this tool wrote)")]
HoursOption = Annotated[str | None, typer.Option(
    metavar="H,H", help="Nominal hours (UTC) to keep, e.g. 0,12 (default: every hour)")]
YearsOption = Annotated[str | None, typer.Option(
    metavar="A-B", help="Years to keep, inclusive, e.g. 2000-2014 (default: every year)")]
TopOption = Annotated[float, typer.Option(
    metavar="M", help="Top of the profiles (m): soundings that stop below it are dropped")]
GapOption = Annotated[float, typer.Option(
    metavar="M", help="Widest gap between wind levels (m), from the station's surface up "
    "to the top")]


def _month_list(text: str, extra: bool) -> list[int]:
    """``--month``: 1-12 (and with ``extra`` annual, or all: the twelve and annual)."""
    from launchtool.winds.model import ANNUAL

    word = text.strip().lower()
    if extra and word == "all":
        return [*range(1, 13), ANNUAL]
    if extra and word == "annual":
        return [ANNUAL]
    try:
        month = int(word)
    except ValueError:
        month = 0
    if not 1 <= month <= 12:
        raise InputError(None, "--month", f"must be 1-12{', annual or all' if extra else ''}, "
                         f"got {text!r}")
    return [month]


def _one_month(text: str | None) -> int | None:
    """``--month`` of a model file: 1-12 or annual (None: the file's only month)."""
    if text is None:
        return None
    from launchtool.winds.model import ANNUAL

    return ANNUAL if text.strip().lower() == "annual" else _month_list(text, False)[0]


def _selection(month: int | None, hours: str | None, years: str | None) -> Any:
    from launchtool.winds.soundings import Selection

    hour_list = None
    if hours is not None:
        try:
            hour_list = tuple(sorted({int(h) for h in hours.split(",")}))
        except ValueError:
            hour_list = (-1,)
        if not all(0 <= h <= 23 for h in hour_list):
            raise InputError(None, "--hours", f"must be hours 0-23 separated by commas, got "
                             f"{hours!r}")
    year_range = None
    if years is not None:
        found = re.fullmatch(r"\s*(\d{4})\s*(?:-\s*(\d{4})\s*)?", years)
        if found is None or int(found[2] or found[1]) < int(found[1]):
            raise InputError(None, "--years", f"must be a year or a range A-B (A <= B), got "
                             f"{years!r}")
        year_range = (int(found[1]), int(found[2] or found[1]))
    return Selection(month, hour_list, year_range)


def _check_seed(seed: int) -> None:
    from launchtool.config.base import MAX_SEED

    if not 0 <= seed <= MAX_SEED:
        raise InputError(None, "--seed", f"must be 0 to {MAX_SEED}, got {seed}")


def _limits(top_m: float, max_gap_m: float) -> Any:
    from launchtool.winds.soundings import QualityLimits

    if not 1000.0 <= top_m <= 100_000.0:
        raise InputError(None, "--top-m", f"must be within 1000 and 100000 m, got {top_m:g}")
    if not 10.0 <= max_gap_m <= 100_000.0:
        raise InputError(None, "--max-gap-m", f"must be within 10 and 100000 m, got "
                         f"{max_gap_m:g}")
    return QualityLimits(top_m, max_gap_m)


@_winds_command("import")
def winds_import(
    soundings: Annotated[Path, typer.Argument(
        metavar="SOUNDINGS", help="IGRA-2 station file: NOAA's fixed-width records or the "
        "three-column reduction; plain, gzip or xz", show_default=False)],
    month: MonthOption,
    out: SetOut,
    hours: HoursOption = None,
    years: YearsOption = None,
    top_m: TopOption = 30_000.0,
    max_gap_m: GapOption = 3_000.0,
) -> None:
    """Soundings of one month into a wind set: a profile file per sounding that passes."""
    from launchtool.winds.run import import_soundings

    selection = _selection(_month_list(month, False)[0], hours, years)
    _hold(out, "winds import")
    outcome = import_soundings(soundings, selection, _limits(top_m, max_gap_m), out)
    station = ", ".join(outcome.archive.stations) or "?"
    line = (f"{len(outcome.written)} profiles of {station} ({selection.describe()}) written "
            f"to {out}: of {len(outcome.archive.soundings)} soundings "
            f"{outcome.screening.summary()}")
    terminal.result(line)
    terminal.detail(f"  {soundings}: {outcome.archive.layout}, {outcome.archive.total} "
                    f"soundings; station surface {outcome.archive.surface_m or 0:.0f} m")
    for reason, example in outcome.screening.examples.items():
        terminal.detail(f"  first dropped for {reason}: {example}")


@_winds_command("fit")
def winds_fit(
    source: Annotated[Path, typer.Argument(
        metavar="SOURCE", help="An IGRA-2 sounding file, a wind set folder, or an RRA Table "
        "I file", show_default=False)],
    month: Annotated[str, typer.Option(
        metavar="1-12|annual|all", help="Month to fit (all: the twelve and the annual)")],
    out: Annotated[Path, typer.Option(metavar="MODEL.h5", help="Model file to write")],
    hours: HoursOption = None,
    years: YearsOption = None,
    top_m: TopOption = 30_000.0,
    max_gap_m: GapOption = 3_000.0,
    step_m: Annotated[float, typer.Option(
        metavar="M", help="Level spacing of a model fitted from soundings (m)")] = 250.0,
    correlation_length_km: Annotated[float | None, typer.Option(
        metavar="L", help="RRA only: vertical correlation length (km) instead of the one "
        "learned for the month (docs/winds.md)")] = None,
    form: Annotated[str | None, typer.Option(
        metavar="gaussian|mixture", help="Soundings and sets only: the model's form, a "
        "kernel mixture of the soundings (the default: it passes the held-out tests) or "
        "Gaussian; an RRA table's model is Gaussian (docs/winds.md)")] = None,
    force: ForceOption = False,
) -> None:
    """Fit the monthly vector-wind model (a kernel mixture of soundings, or Gaussian in U
    and V) and write it to HDF5."""
    from launchtool.winds.run import fit_source

    if not 10.0 <= step_m <= 10_000.0:
        raise InputError(None, "--step-m", f"must be within 10 and 10000 m, got {step_m:g}")
    months = _month_list(month, True)
    length = None if correlation_length_km is None else correlation_length_km * 1000.0
    outcome = fit_source(source, months, _selection(None, hours, years),
                         _limits(top_m, max_gap_m), out, step_m=step_m,
                         correlation_length_m=length, form=form, force=force)
    lines = [f"wrote {out}: {len(outcome.models)} month(s) from {outcome.kind} {source.name}"]
    for model in outcome.models:
        p = model.provenance
        shape = ("" if model.mixture is None else
                 f"a kernel mixture of {model.mixture.count} profiles, ")
        lines.append(f"  {p['month_name']}: {len(model.altitude_m)} levels "
                     f"{model.altitude_m[0]:.0f}-{model.altitude_m[-1]:.0f} m, "
                     f"{shape}{model.rank} normals; inter-level: {p['inter_level_choice']}")
        if model.month in outcome.notes:
            lines.append(f"    soundings: {outcome.notes[model.month]}")
    terminal.result(lines[0], "\n".join(lines))
    for model in outcome.models:
        terminal.detail(f"  {model.provenance['month_name']} covariance: "
                        f"{model.provenance['covariance']}; {model.nbytes} bytes in memory")


@_winds_command("fit-change")
def winds_fit_change(
    soundings: Annotated[Path, typer.Argument(
        metavar="SOUNDINGS", help="IGRA-2 station file: NOAA's fixed-width records or the "
        "three-column reduction; plain, gzip or xz", show_default=False)],
    month: Annotated[str, typer.Option(
        metavar="1-12|annual|all", help="Month to fit (all: the twelve and the annual)")],
    out: Annotated[Path, typer.Option(metavar="CHANGE.h5",
                                      help="Wind-change model file to write")],
    hours: HoursOption = None,
    years: YearsOption = None,
    top_m: TopOption = 30_000.0,
    max_gap_m: GapOption = 3_000.0,
    step_m: Annotated[float, typer.Option(
        metavar="M", help="Level spacing of the change's grid (m)")] = 250.0,
    lag_h: Annotated[int, typer.Option(
        metavar="H", help="Lag of the pairs (h); pairs twice as far apart measure the "
        "scaling to other lead times")] = 12,
    force: ForceOption = False,
) -> None:
    """Fit the wind-change model (the change of the wind between soundings --lag-h apart,
    and the power law that scales it to a lead time) and write it to HDF5."""
    import numpy as np

    from launchtool.winds.run import fit_change_source

    if not 10.0 <= step_m <= 10_000.0:
        raise InputError(None, "--step-m", f"must be within 10 and 10000 m, got {step_m:g}")
    if not 1 <= lag_h <= 240:
        raise InputError(None, "--lag-h", f"must be 1 to 240 h, got {lag_h}")
    outcome = fit_change_source(soundings, _month_list(month, True),
                                _selection(None, hours, years), _limits(top_m, max_gap_m),
                                out, lag_h=lag_h, step_m=step_m, force=force)
    lines = [f"wrote {out}: {len(outcome.models)} month(s) of wind change over {lag_h} h from "
             f"{outcome.kind} {soundings.name}"]
    for change in outcome.models:
        p = change.provenance
        sd = np.hypot(change.change.sd_east_mps, change.change.sd_north_mps)
        top = int(np.argmax(sd))
        lines.append(f"  {p['month_name']}: {p['pairs']} pairs, {len(change.altitude_m)} "
                     f"levels; SD of the change up to {change.change.sd_east_mps[top]:.1f} "
                     f"(dU), {change.change.sd_north_mps[top]:.1f} (dV) m/s at "
                     f"{change.altitude_m[top] / 1000:.1f} km; variance x"
                     f"{p['variance_ratio']:.3f} over {2 * lag_h} h: exponent "
                     f"p = {change.exponent:.3f}")
        lines.append(f"    soundings: {outcome.notes[change.month]}")
    terminal.result(lines[0], "\n".join(lines))


@_winds_command("sample")
def winds_sample(
    model: Annotated[Path, typer.Argument(metavar="MODEL.h5", help="Wind model file",
                                          show_default=False)],
    count: Annotated[int, typer.Option(metavar="N", help="Profiles to draw")],
    seed: Annotated[int, typer.Option(metavar="S", help="Seed, 0 or more")],
    out: SetOut,
    month: Annotated[str | None, typer.Option(
        metavar="1-12|annual", help="Month of a file with several")] = None,
) -> None:
    """Draw profiles 0..N-1 of seed S from a model into a wind set."""
    from launchtool.winds.run import sample_model

    _check_seed(seed)
    _hold(out, "winds sample")
    drawn, written = sample_model(model, _one_month(month), count, seed, out)
    terminal.result(f"{len(written)} profiles (samples 0-{count - 1} of seed {seed} of the "
                    f"{drawn.provenance.get('month_name', '')} model {model.name}) written to "
                    f"{out}")


def _level_rows(levels: Any, names: tuple[str, str, str, str, str, str]) -> list[str]:
    """The per-level table of ``winds stats`` (every whole kilometre, or every level with
    ``-v``): ``names`` head the mean, SD, correlation and speed columns."""
    mean_u, mean_v, sd_u, sd_v, r, speed = names
    rows = [f"{'km':>7} {mean_u:>7} {mean_v:>7} {sd_u:>6} {sd_v:>6} {r:>7} "
            f"{speed + ' 50%':>9} {'95%':>6} {'99%':>6}"]
    for k, z in enumerate(levels.altitude_m):
        last = len(levels.altitude_m) - 1
        whole = abs(z / 1000.0 - round(z / 1000.0)) < 1e-6 or k in (0, last)
        if whole or terminal.verbose:
            rows.append(f"{z / 1000:7.3f} {levels.mean_east_mps[k]:7.2f} "
                        f"{levels.mean_north_mps[k]:7.2f} {levels.sd_east_mps[k]:6.2f} "
                        f"{levels.sd_north_mps[k]:6.2f} {levels.correlation_east_north[k]:7.3f} "
                        f"{levels.speed_percentiles_mps[k, 0]:9.2f} "
                        f"{levels.speed_percentiles_mps[k, 1]:6.2f} "
                        f"{levels.speed_percentiles_mps[k, 2]:6.2f}")
    return rows


@_winds_command("stats")
def winds_stats(
    source: Annotated[Path, typer.Argument(metavar="SET|MODEL.h5",
                                           help="A wind set folder, a model file or a "
                                           "wind-change model file", show_default=False)],
    month: Annotated[str | None, typer.Option(
        metavar="1-12|annual", help="Month of a model file with several")] = None,
    count: Annotated[int, typer.Option(
        metavar="N", help="Model draws for the shear distribution")] = 2000,
    seed: Annotated[int, typer.Option(metavar="S", help="Seed of those draws")] = 0,
    step_m: Annotated[float, typer.Option(
        metavar="M", help="Level spacing of a set's statistics (m)")] = 250.0,
    lead_h: Annotated[float | None, typer.Option(
        metavar="H", help="Wind-change model only: the lead time (h) of the change "
        "(default: the lag it was measured at)")] = None,
    out: FolderOption = None,
    force: ForceOption = False,
) -> None:
    """Per-level mean U and V, SDs, R(U,V), speed percentiles and the largest 1 km shear
    of a set or a model; of a wind-change model the mean and SD of dU and dV, R and the
    percentiles of |dW| over the lead time; printed, and written as JSON and a figure."""
    import numpy as np

    from launchtool.winds.change import is_change_file
    from launchtool.winds.run import change_stats, source_stats

    _check_seed(seed)
    if not 10.0 <= step_m <= 10_000.0:
        raise InputError(None, "--step-m", f"must be within 10 and 10000 m, got {step_m:g}")
    chosen = _one_month(month)
    name = source.name if source.is_dir() else source.stem
    suffix = "" if chosen is None else f"_{chosen:02d}"
    folder = out or Path("out") / "winds" / f"{name}{suffix}_stats"
    _hold(folder, "winds stats")
    if is_change_file(source):
        changed = change_stats(source, chosen, lead_h, folder, force)
        levels = changed.levels
        lead = changed.lead_time_h
        rows = _level_rows(levels, ("mean dU", "mean dV", "SD dU", "SD dV", "R", "|dW|"))
        largest = int(np.argmax(np.hypot(levels.sd_east_mps, levels.sd_north_mps)))
        summary = (f"over {lead:g} h (measured over {changed.change.lag_h:g} h, scaled by "
                   f"(t / {changed.change.lag_h:g} h)^{changed.change.exponent / 2:.3f}): "
                   f"largest SD dU {levels.sd_east_mps[largest]:.2f}, dV "
                   f"{levels.sd_north_mps[largest]:.2f} m/s at "
                   f"{levels.altitude_m[largest] / 1000:.1f} km; 99 % |dW| up to "
                   f"{levels.speed_percentiles_mps[:, 2].max():.1f} m/s")
        full = [changed.description, *rows, f"wind change {summary}",
                f"  wrote {folder / 'wind_change_stats.json'} and "
                f"{folder / 'wind_change_stats.png'}"]
        terminal.result(f"{source}: wind change {summary}", "\n".join(full))
        return
    if lead_h is not None:
        raise InputError(None, "--lead-h", "is for a wind-change model (`winds fit-change`)")
    outcome = source_stats(source, chosen, count, seed, folder, step_m, force)
    shear = outcome.shear.percentiles()
    levels = outcome.levels
    mean_speed = np.hypot(levels.mean_east_mps, levels.mean_north_mps)
    strongest = int(np.argmax(mean_speed))
    shear_text = (f"largest {outcome.shear.layer_m / 1000:g} km shear ({outcome.shear.source}):"
                  f" median {shear['p50']:.1f}, 95 % {shear['p95']:.1f}, 99 % "
                  f"{shear['p99']:.1f}, max {shear['max']:.1f} m/s" if shear else
                  f"largest {outcome.shear.layer_m / 1000:g} km shear: no profile spans "
                  f"{outcome.shear.layer_m:g} m")
    mean_text = (f"strongest mean wind {mean_speed[strongest]:.1f} m/s at "
                 f"{levels.altitude_m[strongest] / 1000:.1f} km; "
                 f"99 % speed up to {levels.speed_percentiles_mps[:, 2].max():.1f} m/s")
    rows = _level_rows(levels, ("mean U", "mean V", "SD U", "SD V", "R(U,V)", "speed"))
    full = [outcome.description, *rows, shear_text, mean_text,
            f"  wrote {folder / 'wind_stats.json'} and {folder / 'wind_stats.png'}"]
    terminal.result(f"{source}: {shear_text}; {mean_text}", "\n".join(full))


def main() -> None:
    """Console entry point: the app (which turns errors into one line and an exit status)
    with Ctrl-C and SIGTERM routed to a clean stop."""
    interruption.install()
    # pydantic looks for plugins in every installed distribution's entry points when it
    # builds the first input model (0.03 s of every command); the command line uses none.
    os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "1")
    try:
        app(prog_name="launchtool")
    except interruption.SignalStopError as stop:
        # A signal before the command ran (while the command line is parsed): the same one
        # line and exit status as during it.
        terminal.error(f"interrupted ({stop})")
        sys.exit(ExitStatus.INTERRUPTED)
    except SystemExit as done:
        if done.code == ExitStatus.WRITE_FAILED:
            # After a failed HDF5 write the library's objects can crash the interpreter's
            # teardown (a segfault, exit 139, after the one-line error): the error is
            # reported and the outputs are settled, so leave with the promised status now.
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(ExitStatus.WRITE_FAILED)
        raise


if __name__ == "__main__":
    main()
