"""Shared fixtures: repository paths, a scratch copy of the sample missions, the command
line run as a user runs it, and waits for a running process's events."""

from __future__ import annotations

import os
import queue
import shutil
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
MISSIONS = REPO / "missions"
WINDS = REPO / "winds"
TEST_DATA = REPO / "tests" / "data"


@pytest.fixture()
def mission_copy(tmp_path: Path) -> Path:
    """A writable copy of missions/ and winds/ laid out as in the repository."""
    shutil.copytree(MISSIONS, tmp_path / "missions")
    shutil.copytree(WINDS, tmp_path / "winds")
    return tmp_path / "missions"


def _compile_point_mass() -> None:
    """The point-mass models' recorded flight (3DOF and enhanced are one specialisation)."""
    from launchtool.simulation.run import fly, prepare

    fly(*prepare(MISSIONS / "heavy_185km.yaml", model="enhanced")[:2], model="enhanced")


def _compile_6dof() -> None:
    """The 6DOF's flight, commanded by a linear pitch-over: the code compiled is the same for
    any command table, and this one needs no point-mass flight first."""
    from launchtool.simulation.run import fly, prepare

    command = (np.array([0.0, 150.0]), np.radians([90.0, 40.0]), np.zeros(2))
    fly(*prepare(MISSIONS / "heavy_185km.yaml", model="6dof", command=command)[:2],
        record=False, model="6dof")


GUIDED = MISSIONS / "heavy_185km_guided.yaml"


def _compile_guided() -> None:
    """The point-mass models' flight with guided upper stages (a guidance record of its
    own: another specialisation of the core)."""
    from launchtool.simulation.run import fly, prepare

    fly(*prepare(GUIDED)[:2])


def _compile_guided_6dof() -> None:
    """The 6DOF's flight with guided upper stages (``compare`` of a guided mission)."""
    from launchtool.simulation.run import fly, prepare

    command = (np.array([0.0, 150.0]), np.radians([90.0, 40.0]), np.zeros(2))
    fly(*prepare(GUIDED, model="6dof", command=command)[:2], record=False, model="6dof")


def _threaded_batch(mission: Path) -> None:
    from launchtool.simulation.batch import THREADED_MIN_CASES, propagate_cases
    from launchtool.simulation.run import prepare

    propagate_cases([prepare(mission)[0]] * THREADED_MIN_CASES)


def _compile_batch() -> None:
    """The threaded batch of point-mass cases (an optimiser's gradient, a dispersion
    chunk): a compiled loop of its own around the flight."""
    _threaded_batch(MISSIONS / "heavy_185km.yaml")


def _compile_guided_batch() -> None:
    """The threaded batch of guided point-mass cases."""
    _threaded_batch(GUIDED)


CORE_PIECES = {"point_mass": _compile_point_mass, "6dof": _compile_6dof,
               "guided": _compile_guided, "guided_6dof": _compile_guided_6dof,
               "batch": _compile_batch, "guided_batch": _compile_guided_batch}


def _cache_folder() -> Path:
    cache = Path(os.environ["NUMBA_CACHE_DIR"])  # set by launchtool's import
    cache.mkdir(parents=True, exist_ok=True)
    return cache


def compile_core() -> None:
    """Compile the numerical core of the point-mass models and of the 6DOF in this process,
    or load it from numba's cache, each piece under its lock beside the cache (a test
    worker compiling it meanwhile is waited for: :func:`piece_in_cache`)."""
    from launchtool.numerics import exclusive

    for piece in ("point_mass", "6dof"):
        with exclusive(_cache_folder() / f"suite-core-{piece}.lock"):
            CORE_PIECES[piece]()


# What each test worker compiles first, the two lists of about equal compile time (CPU on
# an empty cache, measured one piece after another: point mass 26 s, guided 22 s, guided
# batch 25 s; 6DOF 29 s, batch 20 s, guided 6DOF 23 s), each piece after the pieces whose
# code it links (PIECE_NEEDS): a piece compiled before those would compile them again.
WORKER_PIECES = (("point_mass", "guided", "guided_batch"), ("6dof", "batch", "guided_6dof"))
PIECE_NEEDS = {"batch": ("point_mass",), "guided_batch": ("guided",),
               "guided_6dof": ("6dof", "guided")}


def piece_in_cache(piece: str) -> None:
    """Make sure that numba's cache holds ``piece`` of the core (and the pieces it links):
    compile it in this process unless a test worker did, under the piece's lock beside
    the cache, so that a worker asking for a piece another one is compiling waits for it
    instead of compiling it too. A worker that finds the piece made loads nothing (its
    tests load what they fly)."""
    from launchtool.numerics import exclusive

    for needed in PIECE_NEEDS.get(piece, ()):
        piece_in_cache(needed)
    cache = _cache_folder()
    made = cache / f"suite-core-{piece}.made"  # the cache's folder is the source's own
    with exclusive(cache / f"suite-core-{piece}.lock"):
        if not made.is_file():
            CORE_PIECES[piece]()
            made.touch()


def pytest_sessionstart(session: pytest.Session) -> None:
    """A parallel test worker (make test) makes sure, before its first test, that numba's
    cache holds every piece of the core, compiling in its own process the pieces of its
    list (:data:`WORKER_PIECES`: even workers the first, odd ones the second) while the
    other worker compiles the others, then waiting for those. The commands its tests start,
    and its own tests, then load what they fly from the cache, which the workers share
    (numba's cache is safe for writers at once: launchtool/numerics.py); none compiles a
    piece that another process is compiling at that moment, nor the same piece twice."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker:
        mine = WORKER_PIECES[int(worker.removeprefix("gw")) % len(WORKER_PIECES)]
        for piece in (*mine, *CORE_PIECES):
            piece_in_cache(piece)


def pytest_configure(config: pytest.Config) -> None:
    """The test files go to the parallel workers in the order of
    :func:`pytest_collection_modifyitems`, not in xdist's own (files of more tests first),
    which sent a file of one or two long optimisations last."""
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The files with more slow tests first, each file's tests in their order: the
    parallel workers (a file at a time each) take the long files while both are busy and
    end on short ones together, instead of one finishing a long file while the other has
    nothing left."""
    slow = Counter(item.path for item in items if item.get_closest_marker("slow"))
    items.sort(key=lambda item: -slow[item.path])  # stable: files stay whole, in order


@pytest.fixture(scope="session")
def compiled_core() -> None:
    """The core compiled or loaded (:func:`compile_core`): a test that reads a command's
    stderr then sees no first-run notice, whatever the cache held before the session (the
    compile is paid once either way)."""
    compile_core()


# A folder that every worker of this test run shares (set by the session fixture below).
_shared: dict[str, Path] = {}


@pytest.fixture(scope="session", autouse=True)
def _shared_folder(tmp_path_factory: pytest.TempPathFactory) -> None:
    """The folder of this run's base temporary folder that the xdist workers share (each
    worker's own is a folder inside it), or this process's own without xdist."""
    base = tmp_path_factory.getbasetemp()
    _shared["folder"] = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _optimise_one_start_plan(folder: Path) -> Path:
    from launchtool.dispersions.inputs import load_inputs
    from launchtool.optimize.run import run_optimize

    outcome = run_optimize(load_inputs(MISSIONS / "heavy_185km.yaml", None, None).planning,
                           folder / "optimize", starts=1)
    assert outcome.converged
    steering = folder / "plan.yaml"
    shutil.copy(outcome.steering_path, steering)
    return steering


def one_start_plan(folder: Path) -> Path:
    """A converged plan of the sample mission in its planning wind (one optimiser start:
    the tests need a plan that flies, not the best one), as a steering file of its own,
    out of its run folder, in ``folder``.

    The plan is optimised once per test run, by the first test worker that asks, under a
    lock in the workers' shared folder; every caller gets its own copy of that file (the
    same optimisation gives the same bits, so a copy is what the caller would make)."""
    from launchtool.numerics import exclusive

    shared = _shared["folder"] / "one_start_plan"
    with exclusive(_shared["folder"] / "one_start_plan.lock"):
        if not (shared / "plan.yaml").is_file():
            shared.mkdir(exist_ok=True)
            _optimise_one_start_plan(shared)
    steering = folder / "plan.yaml"
    shutil.copy(shared / "plan.yaml", steering)
    return steering


def run_cli(*args: str, cwd: Path = REPO, timeout_s: float = 1200
            ) -> subprocess.CompletedProcess[str]:
    """Run the command line the way a user would, in a separate process."""
    return subprocess.run([sys.executable, "-m", "launchtool.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout_s)


def run_cli_in_process(*args: str) -> subprocess.CompletedProcess[str]:
    """The command line run inside this process (the same app, exit codes and streams,
    without the 1-2 s interpreter start): for the many bad-input cases, which are refused
    before any flight. The working folder is the repository, as for :func:`run_cli`."""
    import os

    from typer.testing import CliRunner

    from launchtool.cli import app

    previous = os.getcwd()
    os.chdir(REPO)
    try:
        result = CliRunner().invoke(app, list(args), prog_name="launchtool")
    finally:
        os.chdir(previous)
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return subprocess.CompletedProcess(list(args), result.exit_code, result.stdout,
                                       result.stderr)


# A test that waits for an event gives up only after this long: passing it means a hang,
# never a slow or loaded machine.
AWAIT_S = 600.0
POLL_S = 0.01  # how often a file or a state is looked at while it is awaited


def await_true(condition: Callable[[], bool], what: str,
               process: subprocess.Popen | None = None, timeout_s: float = AWAIT_S) -> None:
    """Return as soon as ``condition()`` holds (a file appeared, a state changed). Fails
    if ``process`` ends first, or after ``timeout_s``. Polling is the only way to await a
    file with the standard library; the poll is short, and nothing is assumed about how
    long the event takes."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if process is not None and process.poll() is not None and not condition():
            raise AssertionError(f"the process ended (exit {process.returncode}) before "
                                 f"{what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {timeout_s:.0f} s (a hang)")
        time.sleep(POLL_S)


class LineWatch:
    """The lines of a running process's text stream, read on a thread as they come, so
    that a test awaits a line with a deadline (a bare ``for line in stream`` waits for
    ever on a process that hangs without a word)."""

    def __init__(self, stream: IO[str]):
        self.lines: list[str] = []
        self._queue: queue.Queue[str | None] = queue.Queue()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[str]) -> None:
        for line in stream:
            self.lines.append(line)
            self._queue.put(line)
        self._queue.put(None)

    def await_line(self, wanted: Callable[[str], bool], what: str,
                   timeout_s: float = AWAIT_S) -> str:
        """The first line not yet seen for which ``wanted`` holds."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                line = self._queue.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise AssertionError(f"{what}: not within {timeout_s:.0f} s (a hang)"
                                     ) from None
            if line is None:
                raise AssertionError(f"the stream ended before {what}:\n{self.text()}")
            if wanted(line):
                return line

    def text(self, timeout_s: float = AWAIT_S) -> str:
        """Every line of the stream, once it ended (the process exited)."""
        self._thread.join(timeout_s)
        assert not self._thread.is_alive(), f"the stream did not end within {timeout_s} s"
        return "".join(self.lines)


def iteration_line(at_least: int) -> Callable[[str], bool]:
    """Whether a line of an optimisation's progress (on stderr, an iteration number first)
    counts at least ``at_least`` iterations."""
    def counted(line: str) -> bool:
        fields = line.split()
        return bool(fields) and fields[0].isdigit() and int(fields[0]) >= at_least

    return counted


def colour_pixels(png: Path, colour: str, axes: object | None = None,
                  alpha: float = 1.0) -> int:
    """How many pixels of a PNG written by launchtool have ``colour`` (a matplotlib colour,
    drawn with ``alpha`` over the white background), within ``axes`` (a matplotlib Axes of
    the figure that was written: its area after the layout) or in the whole image."""
    from matplotlib.colors import to_rgb
    from matplotlib.image import imread

    image = imread(png)[:, :, :3]
    if axes is not None:
        box = axes.get_position()  # type: ignore[attr-defined]
        height, width = image.shape[:2]
        image = image[int((1.0 - box.y1) * height):int((1.0 - box.y0) * height),
                      int(box.x0 * width):int(box.x1 * width)]
    wanted = alpha * np.array(to_rgb(colour)) + (1.0 - alpha)
    return int(np.sum(np.abs(image - wanted).max(axis=2) < 0.04))


def files_opened(run: Callable[[], subprocess.CompletedProcess[str]]
                 ) -> tuple[subprocess.CompletedProcess[str], Counter[str]]:
    """Run ``run()`` in this process and count the files it opens (real paths), by
    Python's audit hook ("open" events). A hook cannot be removed: it stays installed and
    stops counting when ``run`` returns."""
    opened: Counter[str] = Counter()
    watching = [True]

    def count(event: str, args: tuple) -> None:
        if event == "open" and watching[0] and isinstance(args[0], str | bytes | os.PathLike):
            opened[os.path.realpath(os.fsdecode(args[0]))] += 1

    sys.addaudithook(count)
    try:
        result = run()
    finally:
        watching[0] = False
    return result, opened

