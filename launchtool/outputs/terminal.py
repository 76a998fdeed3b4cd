"""What the commands print, at the verbosity the command line asked for.

One object, :data:`terminal`, holds the running command's verbosity (``--quiet``, default,
``--verbose``; set by the command decorator of :mod:`launchtool.cli`), and every command
prints through it:

- :meth:`Terminal.result`: the result (stdout), at every verbosity: one line with
  ``--quiet``, else its longer form;
- :meth:`Terminal.say`: the rest of the summary (stdout), not with ``--quiet``;
- :meth:`Terminal.detail`: more of it (stdout), only with ``--verbose``;
- :meth:`Terminal.progress`: progress and notices (stderr), not with ``--quiet``;
- :meth:`Terminal.note`: more progress (stderr), only with ``--verbose``;
- :meth:`Terminal.error`: one line on stderr, always.

Results go to stdout and the rest to stderr, so ``launchtool ... > result.txt`` keeps the
results and still shows the progress.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import Any

import typer

# What a first compile costs here, per compiled core (the point-mass models share one; the
# 6DOF's rigid body is the other): 49 s and 48 s on this project's 2-core machine, measured
# with an empty numba cache (the README's first_run_compile_s is the same 3DOF figure).
CORE_COMPILE_S = 50.0
# The numerical core: the compiled functions of this package, the propagator and the batch.
# An outermost compile of anything else (the small kernels the records are built with, a
# few seconds in all) is not announced: the notice then comes only with the flight, after
# every input check, and never before a refusal.
CORE_PACKAGE = "launchtool.simulation"
# The optimiser's progress lines: what the columns are.
ITERATION_COLUMNS = "iteration, margin, worst violation (in tolerances)"


class Verbosity(enum.IntEnum):
    """How much a command prints."""

    QUIET = 0
    NORMAL = 1
    VERBOSE = 2


def compile_notice(cores: int) -> str:
    """The first-run notice for a command that may compile ``cores`` compiled cores."""
    minutes = max(1, round(cores * CORE_COMPILE_S / 60.0))
    return (f"compiling the numerical core (first run only, about {minutes} "
            f"minute{'s' if minutes > 1 else ''})")


class Terminal:
    """The printing of the running command (see the module's docstring)."""

    def __init__(self) -> None:
        self.verbosity = Verbosity.NORMAL
        self._console: Any = None
        self._watcher: Any = None

    @property
    def console(self) -> Any:
        """The rich console of the progress lines (stderr), made when first printed to:
        a command that prints no progress (``simulate`` with its code cached) does not
        import rich."""
        if self._console is None:
            from rich.console import Console

            # stderr is looked up at each print: a test runner may swap it between commands.
            self._console = Console(stderr=True, highlight=False, soft_wrap=True)
        return self._console

    @console.setter
    def console(self, console: Any) -> None:
        self._console = console

    def begin(self, verbosity: Verbosity) -> None:
        """Start a command at ``verbosity``."""
        self.end()
        self.verbosity = verbosity

    def end(self) -> None:
        """End a command: stop watching compilation, back to the default verbosity."""
        if self._watcher is not None:
            self._watcher.close()
            self._watcher = None
        self.verbosity = Verbosity.NORMAL

    @property
    def quiet(self) -> bool:
        """``--quiet``: only errors and the final one-line result."""
        return self.verbosity == Verbosity.QUIET

    @property
    def verbose(self) -> bool:
        """``--verbose``: the details too."""
        return self.verbosity == Verbosity.VERBOSE

    def result(self, line: str, full: str | None = None) -> None:
        """The command's result: ``line`` with --quiet, else ``full`` (its longer form,
        several lines), or ``line`` when it has none."""
        typer.echo(line if self.quiet or full is None else full)

    def say(self, text: str) -> None:
        """A line of the summary (not with --quiet)."""
        if not self.quiet:
            typer.echo(text)

    def detail(self, text: str) -> None:
        """A line of detail (--verbose only)."""
        if self.verbose:
            typer.echo(text)

    def progress(self, text: str) -> None:
        """A progress line on stderr (not with --quiet)."""
        if not self.quiet:
            self.console.print(text, markup=False)

    def note(self, text: str) -> None:
        """A progress line of detail on stderr (--verbose only)."""
        if self.verbose:
            self.console.print(text, markup=False)

    def error(self, text: str, red: bool = False) -> None:
        """``error: TEXT`` as one line on stderr, at every verbosity."""
        line = " ".join(f"error: {text}".split())  # one line whatever the text holds
        typer.secho(line, err=True, fg="red" if red else None)

    def iterations(self) -> Callable[[int, float, float], None]:
        """The optimiser's progress callback: one line per iteration (not with --quiet),
        the columns of :data:`ITERATION_COLUMNS`; a failed flight's margin is ``n/a``."""

        def show(iteration: int, margin_kg: float, worst: float) -> None:
            shown = "n/a" if math.isnan(margin_kg) else f"{margin_kg:.1f}"
            self.progress(f"  {iteration:4d}  {shown:>12} kg  {worst:10.3g}")

        return show

    def watch_compilation(self, cores: int) -> None:
        """Until the command ends, tell the user while numba compiles: the first-run notice
        (for ``cores`` compiled cores), with a spinner on a terminal, one plain line
        elsewhere; nothing with --quiet. A run whose compiled code is cached says nothing."""
        if self._watcher is None and not self.quiet:
            self._watcher = _CompileWatcher(self, compile_notice(cores))


terminal = Terminal()


class _CompileWatcher:
    """Listens to numba's compile events (one per function compiled; a cache hit raises
    none, so a warm cache is detected exactly and at no cost). The notice is shown from the
    first outermost compile of the core (:data:`CORE_PACKAGE`) on; the spinner runs while
    such a compile lasts."""

    def __init__(self, owner: Terminal, notice: str) -> None:
        from numba.core import event

        self.owner = owner
        self.notice = notice
        self.depth = 0
        self.told = False
        self.spinner: Any = None
        watcher = self

        class Listener(event.Listener):
            def on_start(self, started: event.Event) -> None:
                function = getattr(started.data.get("dispatcher"), "py_func", None)
                watcher.start(getattr(function, "__module__", "") or "")

            def on_end(self, _event: event.Event) -> None:
                watcher.stop()

        self.listener = Listener()
        self._event = event
        event.register("numba:compile", self.listener)

    def start(self, module: str) -> None:
        """A compile of a function of ``module`` starts (a nested one is only counted)."""
        self.depth += 1
        if self.depth > 1 or not (module == CORE_PACKAGE
                                  or module.startswith(CORE_PACKAGE + ".")):
            return
        console = self.owner.console
        if console.is_terminal:
            self.spinner = console.status(self.notice)
            self.spinner.start()
        elif not self.told:
            console.print(self.notice, markup=False)
        self.told = True

    def stop(self) -> None:
        """A compile ends."""
        self.depth -= 1
        if self.depth > 0:
            return
        if self.spinner is not None:
            self.spinner.stop()
            self.spinner = None

    def close(self) -> None:
        """Stop listening (and spinning)."""
        self._event.unregister("numba:compile", self.listener)
        if self.spinner is not None:
            self.spinner.stop()
            self.spinner = None
