"""Ctrl-C and SIGTERM: one line, exit 130, the best point written; and the exit status of a
compare whose plan cannot converge."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize
import yaml

import launchtool.interruption as interruption
import launchtool.optimize.driver as driver
from launchtool.optimize.driver import RESTORE_ABOVE, optimize, worst_violation
from launchtool.optimize.nlp import TrajectoryNLP
from launchtool.optimize.variables import bind_variables, steering_document
from launchtool.simulation.run import prepare
from tests.conftest import (
    AWAIT_S,
    MISSIONS,
    REPO,
    LineWatch,
    await_true,
    iteration_line,
    run_cli_in_process,
)

HEAVY = MISSIONS / "heavy_185km.yaml"
STOP_AT = 3  # the iteration after which the deterministic interruptions below stop a solve


def _interrupt_after_iterations(arguments: list[str], iterations: int, signum: int
                                ) -> subprocess.CompletedProcess[str]:
    """Run a command, send ``signum`` once its progress shows ``iterations`` iterations."""
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", *arguments], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout is not None and process.stderr is not None
    stdout, stderr = LineWatch(process.stdout), LineWatch(process.stderr)
    stderr.await_line(iteration_line(iterations), f"the line of iteration {iterations}")
    process.send_signal(signum)
    process.wait(timeout=AWAIT_S)
    return subprocess.CompletedProcess(arguments, process.returncode, stdout.text(),
                                       stderr.text())


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_optimize_stops_cleanly_and_keeps_the_best_point(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "opt"
    result = _interrupt_after_iterations(["optimize", str(HEAVY), "--starts", "4", "--out",
                                          str(out)], 5, signum)
    assert result.returncode == 130, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: interrupted") and "optimized_steering.yaml" in last
    steering = yaml.safe_load((out / "optimized_steering.yaml").read_text())
    assert steering["phases"]
    report = json.loads((out / "report.json").read_text())
    assert report["converged"] is False and report["propellant_margin_kg"] is None
    assert report["optimizer_message"].startswith("interrupted")


@pytest.mark.slow
def test_interrupt_outside_the_optimiser_is_one_line(tmp_path: Path) -> None:
    """SIGINT while a dispersion set flies (no best point to keep): one line, exit 130, the
    committed chunks kept for --resume, no final file."""
    plan = tmp_path / "plan"
    assert run_cli_in_process("optimize", str(HEAVY), "--out", str(plan)).returncode == 0
    out = tmp_path / "disp"
    # A set in the mission's own wind (the design-wind plan optimised just above).
    dispersions = tmp_path / "payload.yaml"
    dispersions.write_text(yaml.safe_dump({"entries": [
        {"target": "payload_mass_kg", "perturbation": "additive", "sigma": 10.0}]}))
    process = subprocess.Popen([sys.executable, "-m", "launchtool.cli", "dispersions",
                                str(HEAVY), "--samples", "100000", "--mode", "open_loop",
                                "--dispersions", str(dispersions), "--workers", "1",
                                "--steering",
                                str(plan / "optimized_steering.yaml"), "--out", str(out)],
                               cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    await_true(lambda: any((out / ".chunks").glob("chunk_*.npz")), "a committed chunk",
               process)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=AWAIT_S)
    assert process.returncode == 130, err
    lines = [line for line in err.strip().splitlines() if line.startswith("error")]
    assert "Traceback" not in err and len(lines) == 1 and "interrupted" in lines[0], err
    assert "--resume" in lines[0]
    assert list((out / ".chunks").glob("chunk_*.npz"))
    assert not (out / "dispersions.h5").exists() and not (out / "report.json").exists()


def test_compare_whose_plan_cannot_converge_exits_1_and_writes_the_report(
        tmp_path: Path, mission_copy: Path) -> None:
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    data["target"]["inclination_deg"] = 20.0  # below the latitude, due east: unreachable
    data["target"]["tolerances"]["inclination_deg"] = 0.1
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "cmp"
    result = run_cli_in_process("compare", str(mission), "--out", str(out))
    assert result.returncode == 1, result.stderr
    line = result.stderr.strip().splitlines()[-1]
    assert "did not converge" in line and str(out / "plan_3dof" / "report.md") in line
    report = json.loads((out / "plan_3dof" / "report.json").read_text())
    assert report["converged"] is False
    assert (out / "plan_3dof" / "report.md").is_file()


@pytest.fixture()
def signals_routed(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """SIGINT and SIGTERM go through launchtool's handler for one test (pytest's handlers
    come back after it), and no stop request outlives the test."""
    monkeypatch.setitem(interruption._state, "signal", None)
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    interruption.install()
    yield
    for signum, handler in previous.items():
        signal.signal(signum, handler)


@pytest.fixture()
def far_start(mission_copy: Path) -> Path:
    """The heavy mission with the pitch-over rate at its upper bound: the start does not
    reach orbit, so the solve restores feasibility before its first iteration."""
    mission = mission_copy / "heavy_185km.yaml"
    data = yaml.safe_load(mission.read_text())
    variable = data["optimization"]["variables"][0]
    variable["initial"] = variable["upper"]
    mission.write_text(yaml.safe_dump(data, sort_keys=False))
    return mission


def _nlp(mission: Path) -> TrajectoryNLP:
    problem, info, _ = prepare(mission, model="3dof")
    return TrajectoryNLP(problem, info, bind_variables(info.mission, problem, info))


def _record_iterates(monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """The iterates scipy's minimize reports to the driver's callback, in order (scaled).
    (The driver imports minimize from scipy.optimize in each solve: patched there.)"""
    import scipy.optimize

    reported: list[np.ndarray] = []
    solve = scipy.optimize.minimize

    def recording(*args: object, callback: object, **kwargs: object) -> object:
        def spy(z: np.ndarray, *rest: object) -> object:
            reported.append(z.copy())
            return callback(z, *rest)  # type: ignore[operator]

        return solve(*args, callback=spy, **kwargs)

    monkeypatch.setattr(scipy.optimize, "minimize", recording)
    return reported


def _interrupt_at_iteration(mission: Path, monkeypatch: pytest.MonkeyPatch
                            ) -> tuple[TrajectoryNLP, driver.OptimizationResult, np.ndarray]:
    """Optimise ``mission`` in this process and raise SIGINT from the progress callback of
    iteration STOP_AT (a real signal, not a timed one: the solve stops at the next
    iteration boundary). Returns the NLP, the result and the iterate of STOP_AT."""
    nlp = _nlp(mission)
    reported = _record_iterates(monkeypatch)

    def progress(iteration: int, _margin_kg: float, _worst: float) -> None:
        if iteration == STOP_AT:
            signal.raise_signal(signal.SIGINT)

    assert nlp.info.mission.optimization is not None
    with interruption.graceful():
        result = optimize(nlp, nlp.info.mission.optimization.optimizer, progress)
    assert len(reported) == STOP_AT  # stopped before the solver reported another iterate
    return nlp, result, nlp.full_x(reported[-1])


@pytest.mark.parametrize("start", ["mission values", "far start"])
def test_an_interrupted_solve_returns_the_last_iterate(
        monkeypatch: pytest.MonkeyPatch, signals_routed: None, request: pytest.FixtureRequest,
        start: str) -> None:
    mission = HEAVY if start == "mission values" else request.getfixturevalue("far_start")
    nlp, result, iterate = _interrupt_at_iteration(mission, monkeypatch)
    assert result.interrupted and not result.success and result.iterations == STOP_AT
    assert result.message.startswith(f"interrupted (SIGINT) after {STOP_AT} iterations")
    np.testing.assert_array_equal(result.x, iterate)
    assert np.max(np.abs(result.x - nlp.x_initial)) > 1e-3  # not the start
    # The evaluation is the iterate's: as the progress line of STOP_AT showed it.
    assert nlp.counters.history[-1] == (STOP_AT, result.evaluation.margin_kg,
                                        worst_violation(result.evaluation))
    if start == "far start":
        assert worst_violation(result.initial) > RESTORE_ABOVE  # restoration ran first


def test_an_interrupt_during_restoration_keeps_its_last_point(
        monkeypatch: pytest.MonkeyPatch, signals_routed: None, far_start: Path) -> None:
    """A signal while the far start is restored: the solve keeps the last point the least
    squares accepted (trf takes a Jacobian at its start and at each accepted step)."""
    nlp = _nlp(far_start)
    accepted: list[np.ndarray] = []
    solve = scipy.optimize.least_squares

    def recording(fun: object, x0: np.ndarray, jac: object, **kwargs: object) -> object:
        def spy(z: np.ndarray, *args: object) -> np.ndarray:
            value = jac(z, *args)  # type: ignore[operator]
            accepted.append(z.copy())
            if len(accepted) == STOP_AT:
                signal.raise_signal(signal.SIGINT)
            return value

        return solve(fun, x0, jac=spy, **kwargs)

    monkeypatch.setattr(scipy.optimize, "least_squares", recording)
    assert nlp.info.mission.optimization is not None
    with interruption.graceful():
        result = optimize(nlp, nlp.info.mission.optimization.optimizer)
    assert result.interrupted and result.iterations == 0
    assert len(accepted) == STOP_AT
    np.testing.assert_array_equal(result.x, nlp.full_x(accepted[-1]))
    assert np.max(np.abs(result.x - nlp.x_initial)) > 1e-3  # not the start


# The command line with SIGINT raised by its own progress line of iteration STOP_AT.
_STOP_FROM_PROGRESS = f"""
import signal
from launchtool import cli
from launchtool.outputs.terminal import terminal

shown = terminal.iterations


def iterations():
    show = shown()

    def show_then_stop(iteration, margin_kg, worst):
        show(iteration, margin_kg, worst)
        if iteration == {STOP_AT}:
            signal.raise_signal(signal.SIGINT)

    return show_then_stop


terminal.iterations = iterations
cli.main()
"""


def test_the_cli_writes_the_last_iterate_when_interrupted(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, signals_routed: None) -> None:
    """The steering file and the report of an interrupted `optimize` hold the iterate of the
    iteration it stopped after (found by the same solve stopped in this process)."""
    nlp, _, iterate = _interrupt_at_iteration(HEAVY, monkeypatch)
    out = tmp_path / "opt"
    result = subprocess.run([sys.executable, "-c", _STOP_FROM_PROGRESS, "optimize", str(HEAVY),
                             "--out", str(out)], cwd=REPO, capture_output=True, text=True,
                            timeout=1200)
    assert result.returncode == 130, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith(
        f"error: interrupted (SIGINT) after {STOP_AT} iterations")
    written = yaml.safe_load((out / "optimized_steering.yaml").read_text())
    assert written == steering_document(nlp.info.mission, nlp.bindings, iterate)
    report = json.loads((out / "report.json").read_text())
    assert list(report["variables"].values()) == [float(v) for v in iterate]
    assert report["iterations"] == STOP_AT and report["converged"] is False
