"""Performance figures of launchtool (run by `make bench`; prints, never asserts).

``--json PATH`` also writes the figures under the names the issue tracker uses (seconds or
per-second, as the key says; ``_ms`` keys are milliseconds, ``_MB`` 10^6 bytes). ``--quick``
skips the slow ones (first-run compile, compare, the 100,000-sample Dask set) and draws
20 winds a month for launch availability, not 200;
``--dispersions`` runs only the dispersion figures (launch availability's among them),
``--winds`` only the wind model's.
Targets (issues 13 and 10) are printed beside each figure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEAVY = REPO / "missions" / "heavy_185km.yaml"
GUIDED = REPO / "missions" / "heavy_185km_guided.yaml"
TARGETS = {
    "atmosphere_upper_grid_build_ms": "<= 1000 (paid at import by every process)",
    "trajectory_3dof_ms": "<= 0.6 (issue 22)",
    "trajectory_enhanced_ms": "<= 1.15 x 3dof (enhanced_to_3dof_ratio: the two flown in turn)",
    "trajectory_6dof_ms": "<= 60",
    "batch_3dof_trajectories_per_s": ">= 3000 (issue 22)",
    "evaluations_per_trajectory": "<= 2000",
    "optimize_wall_s": "<= 3",
    "optimize_wall_loaded_s": "<= 4",
    "cold_simulate_s": "<= 1.0 (issue 22; Python's bytecode cached, as installed)",
    "cold_simulate_no_bytecode_s": "(no target: every module compiled from source, as "
                                   "under PYTHONDONTWRITEBYTECODE=1)",
    "first_run_compile_s": "<= 30 (issue 22)",
    "compare_wall_s": "(no target)",
    "dispersions_open_loop_samples_per_s": ">= 1200 (2 workers; issue 22)",
    "dispersions_open_loop_1_worker_samples_per_s": "(no target: the 2-worker speedup's base)",
    "dispersions_open_loop_2_workers_speedup": ">= 1.8 (2 workers over 1; issue 22)",
    "machine_2_process_speedup": "(no target: the host's own, the same flights in 2 processes "
                                 "beside the pairs; the bound of the line above)",
    "dispersions_retarget_samples_per_s": ">= 80 (2 workers; issue 22)",
    "dispersions_retarget_2000_wall_s": "<= 420 (7 min)",
    "guided_to_open_loop_cost_ratio": "<= 1.5",
    "guided_margin_to_open_loop_optimum_kg": "within max(20 kg, 0.3 %)",
    "dispersions_guided_target_met_fraction": ">= 0.99 of samples with propellant left",
    "dispersions_guided_vs_retarget_mean_margin_pct": "within +-0.5 %",
    "dispersions_flight_day_samples_per_s": ">= 10 (2 workers; issue 20)",
    "dispersions_dask_overhead_pct": "<= 10 (a running 2-worker cluster against --workers 2)",
    "dispersions_dask_local2_overhead_pct": "(no target: local:2 starts its cluster in the run)",
    "dispersions_dask_scheduling_overhead_pct": "< 5 (of the workers' compute)",
    "dispersions_dask_100k_peak_rss_MB": "< 1000 (client, scheduler, nannies, workers)",
    "winds_sample_profiles_per_s": "(no target; issue 19)",
    "winds_import_soundings_per_s": "(no target; issue 19: the Edmonton file)",
    "winds_model_bytes": "(no target; issue 19: the Cape January model)",
    "winds_mixture_sample_profiles_per_s": "(no target; issue 19: the Edmonton January "
                                           "mixture)",
    "winds_mixture_model_bytes": "(no target; issue 19: the Edmonton January mixture, in "
                                 "memory)",
    "winds_mixture_file_bytes": "(no target; issue 19: the Edmonton January mixture's HDF5)",
    "winds_fit_change_s": "(no target; issue 20: winds fit-change of the Edmonton file, January)",
    "winds_launch_profiles_per_s": "(no target; issue 20: measured + change over 4 h, Cape)",
    "availability_12_months_wall_s": "<= 600 (2 workers, 200 winds a month, plan included)",
    "availability_12_months_20_winds_wall_s": "(--quick: 20 winds a month, not the target's "
                                              "200)",
    "availability_designs_per_s": "(no target: 2 workers; a design is ~60 trajectories)",
    "performance_point_s": "(no target; issue 24: one point, 185 km, from the mission's "
                           "values, in this process)",
    "performance_30_points_wall_s": "<= 300 (issue 24: 10 altitudes x 3 inclinations, "
                                    "2 workers, the whole command)",
}
DASK_RUNS = 3  # alternating pool and Dask runs of 2000 samples: the median of each
SCALING_RUNS = 5  # pairs of 1- and 2-worker open-loop runs (the speedup: their ratios' median)
RSS_POLL_S = 0.1


def median_time(function: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``function`` in seconds over ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def cli(*args: str) -> list[str]:
    """A launchtool command line in this interpreter."""
    return [sys.executable, "-m", "launchtool.cli", *args]


def bench_atmosphere(figures: dict[str, float]) -> None:
    """The US76 upper atmosphere's integration onto its 0.1 km grid, which every launchtool
    process pays once when it imports the atmosphere."""
    from launchtool.environment import atmosphere

    figures["atmosphere_upper_grid_build_ms"] = median_time(
        atmosphere._build_upper_grid, 20) * 1e3


def bench_trajectories(figures: dict[str, float]) -> None:
    """Single unrecorded trajectories of the sample mission (what the optimiser pays)."""
    from launchtool.simulation.run import attitude_command_history, fly, prepare

    problem, info, _ = prepare(HEAVY)
    trajectory = fly(problem, info, record=False)  # compile / load the cache
    figures["trajectory_3dof_ms"] = median_time(
        lambda: fly(problem, info, record=False), 200) * 1e3
    figures["evaluations_per_trajectory"] = trajectory.evaluations
    figures["margin_3dof_kg"] = trajectory.propellant_margin_kg
    problem_3dof, info_3dof = problem, info
    problem, info, _ = prepare(HEAVY, model="enhanced")
    fly(problem, info, record=False, model="enhanced")
    figures["trajectory_enhanced_ms"] = median_time(
        lambda: fly(problem, info, record=False, model="enhanced"), 200) * 1e3
    # The ratio from the two flown in turn, in thread CPU: two medians taken one after the
    # other see two machines on a shared host (1.06-1.17 in three runs of one afternoon).
    three, enhanced = _interleaved_cpu(
        lambda: fly(problem_3dof, info_3dof, record=False),
        lambda: fly(problem, info, record=False, model="enhanced"), 200)
    figures["enhanced_to_3dof_ratio"] = enhanced / three
    command = attitude_command_history(fly(problem, info, model="enhanced"))
    problem, info, _ = prepare(HEAVY, model="6dof", command=command)
    fly(problem, info, record=False, model="6dof")
    figures["trajectory_6dof_ms"] = median_time(
        lambda: fly(problem, info, record=False, model="6dof"), 30) * 1e3


def bench_batch(figures: dict[str, float]) -> None:
    """1000 cases of the sample mission in one threaded batch (2 threads)."""
    import numba
    import numpy as np

    from launchtool.optimize.variables import CaseBuilder, bind_variables
    from launchtool.simulation.batch import propagate_cases
    from launchtool.simulation.run import prepare

    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    problem, info, _ = prepare(HEAVY)
    bindings = bind_variables(info.mission, problem, info)
    x0 = np.array([b.initial for b in bindings])
    rng = np.random.default_rng(0)
    xs = x0 * (1.0 + 0.01 * rng.standard_normal((1000, x0.size)))
    cases = CaseBuilder(problem, info, bindings).cases(xs)
    propagate_cases(cases[:32])  # compile / load the cache
    seconds = median_time(lambda: propagate_cases(cases), 3)
    figures["batch_3dof_trajectories_per_s"] = len(cases) / seconds


def _optimize_wall() -> float:
    with tempfile.TemporaryDirectory() as tmp:
        command = cli("optimize", str(HEAVY), "--out", tmp)
        subprocess.run(command, check=True, capture_output=True)  # warm the cache
        return median_time(lambda: subprocess.run(command, check=True, capture_output=True),
                           3)


def bench_optimize(figures: dict[str, float]) -> None:
    """Whole `launchtool optimize` process, quiet and beside a CPU-bound process."""
    figures["optimize_wall_s"] = _optimize_wall()
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        figures["optimize_wall_loaded_s"] = _optimize_wall()
    finally:
        burner.kill()
        burner.wait()


def bench_cold_simulate(figures: dict[str, float]) -> None:
    """Whole `launchtool simulate` process, numba cache warm: with Python's bytecode cached
    (in a folder of its own, written by the warm-up run: what an installed package or any
    Python that may write bytecode has), and with every module compiled from source."""
    with tempfile.TemporaryDirectory() as tmp:
        command = cli("simulate", str(HEAVY), "--out", str(Path(tmp) / "bench.h5"))
        cached = {key: value for key, value in os.environ.items()
                  if key != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        uncached = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
        for env, key in ((cached, "cold_simulate_s"), (uncached, "cold_simulate_no_bytecode_s")):
            subprocess.run(command, check=True, capture_output=True, env=env)  # warm the caches
            figures[key] = median_time(
                lambda env=env: subprocess.run(command, check=True, capture_output=True,
                                               env=env), 5)


def bench_first_run(figures: dict[str, float]) -> None:
    """`simulate` of the sample mission in 3DOF with an empty numba cache."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "cache")}
        command = cli("simulate", str(HEAVY), "--out", str(Path(tmp) / "bench.h5"))
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env=env)
        figures["first_run_compile_s"] = time.perf_counter() - start


def bench_compare(figures: dict[str, float]) -> None:
    """Whole `launchtool compare` process, cache warm."""
    with tempfile.TemporaryDirectory() as tmp:
        command = cli("compare", str(HEAVY), "--out", tmp)
        subprocess.run(command, check=True, capture_output=True)
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        figures["compare_wall_s"] = time.perf_counter() - start


def _dispersions(plan_dir: Path, *args: str, parallel: tuple[str, ...] = ("--workers", "2"),
                 out: Path | None = None) -> dict:
    out = out or plan_dir / "run"
    subprocess.run(_dispersions_command(plan_dir, out, *parallel, *args), check=True,
                   capture_output=True)
    return json.loads((out / "report.json").read_text())


def _dispersions_command(plan_dir: Path, out: Path, *args: str) -> list[str]:
    return cli("dispersions", str(HEAVY), "--out", str(out), "--steering",
               str(plan_dir / "plan" / "optimized_steering.yaml"), *args)


def _watched(command: list[str]) -> tuple[float, float]:
    """Run ``command``; its wall time (s) and the peak of the summed resident memory (MB)
    of it and every process under it (workers, nannies), sampled every RSS_POLL_S."""
    import psutil

    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True)
    root = psutil.Process(process.pid)
    peak = 0
    while process.poll() is None:
        total = 0
        try:
            for member in [root, *root.children(recursive=True)]:
                total += member.memory_info().rss
        except psutil.Error:  # a member ended between the listing and the reading
            pass
        peak = max(peak, total)
        time.sleep(RSS_POLL_S)
    wall = time.perf_counter() - start
    if process.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {process.stderr.read()[-2000:]}")
    return wall, peak / 1e6


def _samples(path: Path) -> dict:
    import h5py

    with h5py.File(path) as h5:
        group = h5["samples"]
        return {name: group[name][:] for name in ("index", "status", "propellant_margin_kg",
                                                   "target_met")}


def bench_dispersions(figures: dict[str, float], full: bool) -> None:
    """`launchtool dispersions` on the sample mission, 2 workers, the plan made once first
    (samples/s: flown samples over the time from fan-out to the last chunk, worker start-up
    included). Guided against retarget on the same samples (docs/guidance.md)."""
    import numpy as np

    from launchtool.simulation.results import Status

    with tempfile.TemporaryDirectory() as tmp:
        plan_dir = Path(tmp)
        subprocess.run(cli("dispersions", str(HEAVY), "--samples", "4", "--workers", "1",
                           "--out", str(plan_dir)), check=True, capture_output=True)
        bench_open_loop_scaling(figures, plan_dir)
        samples = "2000" if full else "200"
        start = time.perf_counter()
        report = _dispersions(plan_dir, "--samples", samples, "--procedure", "retarget",
                              out=plan_dir / "retarget")
        if full:
            figures["dispersions_retarget_2000_wall_s"] = time.perf_counter() - start
        figures["dispersions_retarget_samples_per_s"] = report["samples_per_s"]
        report = _dispersions(plan_dir, "--samples", samples, "--procedure", "guided",
                              out=plan_dir / "guided")
        figures["dispersions_guided_samples_per_s"] = report["samples_per_s"]
        guided = _samples(plan_dir / "guided" / "dispersions.h5")
        retarget = _samples(plan_dir / "retarget" / "dispersions.h5")
        inserted = Status.INSERTED.code  # dispersions.h5 stores each sample's status code
        left = guided["status"] != Status.PROPELLANT_DEPLETED.code
        figures["dispersions_guided_target_met_fraction"] = float(
            np.mean(guided["target_met"][left] == 1.0))
        both = (guided["status"] == inserted) & (retarget["status"] == inserted)
        figures["dispersions_guided_vs_retarget_samples"] = int(np.sum(both))
        mean_guided = float(np.mean(guided["propellant_margin_kg"][both]))
        mean_retarget = float(np.mean(retarget["propellant_margin_kg"][both]))
        figures["dispersions_guided_mean_margin_kg"] = mean_guided
        figures["dispersions_retarget_mean_margin_kg"] = mean_retarget
        figures["dispersions_guided_vs_retarget_mean_margin_pct"] = (
            100.0 * (mean_guided - mean_retarget) / mean_retarget)
        # The flight day: a design (~60 trajectories) and two guided flights a sample.
        report = _dispersions(plan_dir, "--samples", "400" if full else "100", "--procedure",
                              "flight_day", out=plan_dir / "flight_day")
        figures["dispersions_flight_day_samples_per_s"] = report["samples_per_s"]
        bench_dispersions_dask(figures, plan_dir, full)


def bench_open_loop_scaling(figures: dict[str, float], plan_dir: Path) -> None:
    """2000 open-loop samples on 1 worker (this process alone) and on 2, SCALING_RUNS pairs
    of runs back to back, each rate as the report states it (the local pool's start-up
    counted: with --steering no plan hides it). The rates are the medians of their runs;
    the 2-worker speedup is the median of the pairs' ratios: on a shared host the machine's
    speed drifts between runs, and the two runs of a pair see about the same machine. Each
    pair also measures the machine's own 2-process speedup of the same flights with no
    dispersion machinery (benchmarks/machine_scaling.py): what the host gave two processes
    then, the bound of the pool's."""
    open_loop = ("--samples", "2000", "--procedure", "open_loop")
    rates: dict[str, list[float]] = {"1": [], "2": []}
    machine = []
    for _ in range(SCALING_RUNS):
        for workers in rates:
            rates[workers].append(_dispersions(plan_dir, *open_loop, parallel=(
                "--workers", workers), out=plan_dir / f"open_loop_{workers}")["samples_per_s"])
        machine.append(float(subprocess.run(
            [sys.executable, str(REPO / "benchmarks" / "machine_scaling.py"), str(HEAVY)],
            check=True, capture_output=True, text=True).stdout))
    one, two = (statistics.median(rates[workers]) for workers in ("1", "2"))
    figures["dispersions_open_loop_samples_per_s"] = two
    figures["dispersions_open_loop_1_worker_samples_per_s"] = one
    figures["dispersions_open_loop_2_workers_speedup"] = statistics.median(
        b / a for a, b in zip(rates["1"], rates["2"], strict=True))
    figures["machine_2_process_speedup"] = statistics.median(machine)


def bench_availability(figures: dict[str, float], full: bool) -> None:
    """`launchtool availability` of the sample mission over the 12 months of the Cape model
    (its dispersion set's wind.model), 2 workers, the whole command as a user runs it (the
    plan optimised first, 4 starts), after a small run that fills the numba cache. The full
    run draws 200 winds a month; --quick 20 (under another key)."""
    winds = 200 if full else 20
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(cli("availability", str(HEAVY), "--months", "1", "--samples", "2",
                           "--workers", "1", "--out", str(Path(tmp) / "warm")), check=True,
                       capture_output=True)
        out = Path(tmp) / "run"
        start = time.perf_counter()
        subprocess.run(cli("availability", str(HEAVY), "--months", "1-12", "--samples",
                           str(winds), "--workers", "2", "--out", str(out)), check=True,
                       capture_output=True)
        key = ("availability_12_months_wall_s" if full
               else "availability_12_months_20_winds_wall_s")
        figures[key] = time.perf_counter() - start
        report = json.loads((out / "report.json").read_text())
        figures["availability_designs_per_s"] = report["run"]["designs_per_s"]


def bench_performance(figures: dict[str, float], full: bool) -> None:
    """One point of `launchtool performance` (the payload at 185 km with a 2000 kg reserve,
    the mission's launch azimuth, from the mission's values: the first point of a line), the
    median of 3 in this process after a warm-up; the full run adds the whole command over 10
    altitudes x 3 inclinations on 2 workers."""
    from launchtool.performance.point import Orbit, solve_point
    from launchtool.performance.sweep import load_performance_inputs

    loaded = load_performance_inputs(HEAVY, 2000.0, None).loaded

    def point() -> None:
        solution = solve_point(loaded, "3dof", Orbit(185.0, math.nan), 2000.0, None, None)
        assert solution.converged, solution.message

    point()  # the compiled core loaded
    figures["performance_point_s"] = median_time(point, 3)
    if not full:
        return
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run(cli("performance", str(HEAVY), "--altitude-km", "150:600:50",
                           "--inclination-deg", "28.6,40,51.6", "--reserve-kg", "2000",
                           "--workers", "2", "--out", tmp), check=True, capture_output=True)
        figures["performance_30_points_wall_s"] = time.perf_counter() - start


def bench_dispersions_dask(figures: dict[str, float], plan_dir: Path, full: bool) -> None:
    """The Dask path (`--scheduler`) on 2 local workers against the local pool's 2 workers
    on the same 2000 open-loop samples, counted from fan-out (the client's connection, the
    job's plugin set up on each worker, the chunks): on a running cluster (started here, as
    a cluster is before the runs it serves, its workers with launchtool's preload) and with
    `local:2`, which starts its cluster in the run (medians of alternating runs); the workers' idle
    share between tasks (Dask's task stream); the 100,000-sample open-loop set (wall time,
    rate, peak memory of every process, file size); the size --histories adds per sample."""
    from distributed import Client, LocalCluster, get_task_stream

    open_loop = ("--samples", "2000", "--procedure", "open_loop")
    rates: dict[str, list[float]] = {"pool": [], "dask": [], "local": []}
    idle = []
    for _ in range(DASK_RUNS):
        rates["pool"].append(_dispersions(plan_dir, *open_loop)["samples_per_s"])
        # Started as docs/dispersions.md tells a user to start a cluster's workers: with
        # launchtool's preload, which loads the compiled flight as each worker starts.
        with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                          preload=["launchtool.dispersions.preload"]) as cluster, \
                Client(cluster) as client, get_task_stream(client) as stream:
            rates["dask"].append(_dispersions(
                plan_dir, *open_loop,
                parallel=("--scheduler", cluster.scheduler_address))["samples_per_s"])
        idle.append(_idle_share_pct(stream.data))
        rates["local"].append(_dispersions(
            plan_dir, *open_loop, parallel=("--scheduler", "local:2"))["samples_per_s"])
    rate = {name: statistics.median(values) for name, values in rates.items()}
    figures["dispersions_pool_2000_samples_per_s"] = rate["pool"]
    figures["dispersions_dask_2000_samples_per_s"] = rate["dask"]
    figures["dispersions_dask_overhead_pct"] = 100.0 * (rate["pool"] / rate["dask"] - 1.0)
    figures["dispersions_dask_local2_overhead_pct"] = 100.0 * (rate["pool"] / rate["local"]
                                                               - 1.0)
    figures["dispersions_dask_scheduling_overhead_pct"] = statistics.median(idle)
    histories = ("--samples", "10000" if full else "2000", "--procedure", "open_loop")
    sizes = []
    for extra in ((), ("--histories",)):
        out = plan_dir / f"histories{len(extra)}"
        _dispersions(plan_dir, *histories, *extra, out=out)
        sizes.append((out / "dispersions.h5").stat().st_size)
    figures["dispersions_histories_bytes_per_sample"] = (sizes[1] - sizes[0]) / int(histories[1])
    if not full:
        return
    out = plan_dir / "dask_100k"
    wall, peak = _watched(_dispersions_command(plan_dir, out, "--samples", "100000", "--procedure",
                                               "open_loop", "--scheduler", "local:2"))
    report = json.loads((out / "report.json").read_text())
    size = (out / "dispersions.h5").stat().st_size
    figures.update({"dispersions_dask_100k_wall_s": wall,
                    "dispersions_dask_100k_samples_per_s": report["samples_per_s"],
                    "dispersions_dask_100k_peak_rss_MB": peak,
                    "dispersions_dask_100k_file_MB": size / 1e6,
                    "dispersions_dask_100k_file_bytes_per_sample": size / 100_000})


def _idle_share_pct(tasks: list[dict]) -> float:
    """Per worker, the share of its span (first task's start to last task's end) spent
    between tasks rather than computing them, averaged over the workers, in %."""
    spans: dict[str, list[tuple[float, float]]] = {}
    for task in tasks:
        for part in task["startstops"]:
            if part["action"] == "compute":
                spans.setdefault(task["worker"], []).append((part["start"], part["stop"]))
    shares = []
    for intervals in spans.values():
        busy = sum(stop - start for start, stop in intervals)
        span = max(stop for _, stop in intervals) - min(start for start, _ in intervals)
        shares.append(1.0 - busy / span)
    return 100.0 * statistics.mean(shares)


def _interleaved_cpu(first: Callable[[], object], second: Callable[[], object],
                     repeats: int) -> tuple[float, float]:
    """Median thread CPU seconds of two functions called in turn ``repeats`` times: the
    two see the same machine (a figure taken after the other would see another load),
    and CPU time leaves out the time the thread waited for a core."""
    first()
    second()
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for function, out in ((first, times[0]), (second, times[1])):
            start = time.thread_time()
            function()
            out.append(time.thread_time() - start)
    return statistics.median(times[0]), statistics.median(times[1])


def bench_guided(figures: dict[str, float]) -> None:
    """The guided sample mission against its open-loop twin (the same first stage: the
    open-loop optimum) per trajectory, flown in turn and timed in thread CPU, and its
    margin against that optimum."""
    from launchtool.optimize.run import run_optimize
    from launchtool.simulation.run import fly, prepare

    with tempfile.TemporaryDirectory() as tmp:
        optimum = run_optimize(HEAVY, Path(tmp))
        twin, twin_info, _ = prepare(HEAVY, optimum.steering_path)
    problem, info, _ = prepare(GUIDED)
    guided = fly(problem, info, record=False)
    open_loop, guided_s = _interleaved_cpu(lambda: fly(twin, twin_info, record=False),
                                           lambda: fly(problem, info, record=False), 200)
    figures["guided_trajectory_ms"] = guided_s * 1e3
    figures["open_loop_twin_trajectory_ms"] = open_loop * 1e3
    figures["guided_to_open_loop_cost_ratio"] = guided_s / open_loop
    figures["guided_margin_kg"] = guided.propellant_margin_kg
    figures["guided_margin_to_open_loop_optimum_kg"] = (
        guided.propellant_margin_kg - optimum.final.propellant_margin_kg)


def _edmonton() -> Path | None:
    """The Edmonton IGRA-2 archive of the shared data beside the checkout, if there."""
    name = "data/winds/igra/edmonton_CAM00071119_2000_2020.txt.xz"
    return next((parent / "shared" / name for parent in REPO.parents[:2]
                 if (parent / "shared" / name).is_file()), None)


def bench_winds(figures: dict[str, float]) -> None:
    """The wind model's draws, the IGRA-2 import, the model's memory, the mixture's, the
    wind-change fit and the launch-time profiles."""
    import numpy as np

    from launchtool.winds.change import launch_time_profile, load_change_model
    from launchtool.winds.fit import fit_mixture, fit_profiles
    from launchtool.winds.model import load_model, write_models
    from launchtool.winds.run import fit_change_source, import_soundings
    from launchtool.winds.soundings import QualityLimits, Selection, read_soundings, screen

    model = load_model(REPO / "winds" / "cape_canaveral" / "cape_canaveral_rra2019.h5", 1)
    count = 10_000
    figures["winds_sample_profiles_per_s"] = count / median_time(
        lambda: model.draws(range(count), 1), 3)
    change = load_change_model(REPO / "winds" / "cape_canaveral_change" /
                               "cape_canaveral_wind_change.h5", 1)
    measured = model.draws(range(1000), 1)

    def launch_profiles() -> None:  # one generator a sample, as the procedure draws
        for i, profile in enumerate(measured):
            launch_time_profile(profile, change, 4.0, np.random.default_rng(
                np.random.SeedSequence(1, spawn_key=(i, 2))))

    figures["winds_launch_profiles_per_s"] = len(measured) / median_time(launch_profiles, 3)
    figures["winds_model_bytes"] = model.nbytes  # the Cape January model
    archive = _edmonton()
    if archive is None:
        print("winds: the shared Edmonton archive is not beside the checkout; import skipped")
        return
    with tempfile.TemporaryDirectory() as folder:
        outcome = []
        wall = median_time(lambda: outcome.append(import_soundings(
            archive, Selection(month=1, hours=(0, 12)), QualityLimits(),
            Path(folder) / "set")), 3)
    figures["winds_import_soundings_per_s"] = outcome[-1].archive.total / wall
    january = read_soundings(archive, Selection(month=1, hours=(0, 12)))
    profiles = screen(january.soundings, QualityLimits(), january.surface_m).profiles
    winds = [p.wind_profile("x") for p in profiles]
    fitted = fit_profiles(winds, {"month": 1})
    figures["winds_model_soundings_bytes"] = fitted.nbytes  # Edmonton January, 250 m
    mixture = fit_mixture(winds, {"month": 1})  # the same soundings, the default form
    figures["winds_mixture_sample_profiles_per_s"] = count / median_time(
        lambda: mixture.draws(range(count), 1), 3)
    figures["winds_mixture_model_bytes"] = mixture.nbytes
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mixture.h5"
        write_models(path, [mixture], "Edmonton January mixture")
        figures["winds_mixture_file_bytes"] = path.stat().st_size
    with tempfile.TemporaryDirectory() as folder:  # read, checked, paired, fitted, written
        figures["winds_fit_change_s"] = median_time(lambda: fit_change_source(
            archive, [1], Selection(hours=(0, 12)), QualityLimits(),
            Path(folder) / "change.h5", force=True), 3)


def main() -> None:
    """Run the benchmarks, print the figures and optionally write them as JSON."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    parser.add_argument("--quick", action="store_true",
                        help="skip first-run, compare and the 100,000-sample set")
    parser.add_argument("--dispersions", action="store_true",
                        help="only the dispersion figures")
    parser.add_argument("--winds", action="store_true", help="only the wind-model figures")
    parser.add_argument("--performance", action="store_true",
                        help="only the performance figures (issue 24)")
    args = parser.parse_args()
    figures: dict[str, float] = {}
    steps = [] if args.dispersions else [bench_atmosphere, bench_trajectories, bench_batch,
                                         bench_cold_simulate, bench_optimize, bench_guided,
                                         bench_winds]
    if not args.quick and not args.dispersions:
        steps += [bench_first_run, bench_compare]
    if args.winds:
        steps = [bench_winds]
    if args.performance:
        steps = []
    for step in steps:
        step(figures)
    if not args.winds and not args.dispersions:
        bench_performance(figures, full=not args.quick)
    if not args.winds and not args.performance:
        bench_dispersions(figures, full=not args.quick)
        bench_availability(figures, full=not args.quick)
    for key, value in figures.items():
        print(f"{key:44s} {value:12.4g}   {TARGETS.get(key, '')}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
