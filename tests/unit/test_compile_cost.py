"""What a first run compiles, and how (issue 22's first-run compile): each test fails if
the cut it names is undone, without timing anything.

(Linked-only and cold libraries, constants compiled once: tests/unit/test_compiled_core.py.)
"""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
from numba import njit
from numba.core import codegen, inline_closurecall, ir
from numba.core.inline_closurecall import InlineWorker

from launchtool import numerics
from launchtool.simulation import propagator
from tests.conftest import MISSIONS, REPO


def test_an_inlined_function_is_made_once_and_copied_once_per_site(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """numerics: numba's untyped passes run over an ``inline="always"`` function once for
    its three call sites (numba ran them at each), and each site copies the callee's
    blocks once (numba copied them twice: the second copy for a value nobody reads). The
    inlined code answers as written."""
    made: list[object] = []
    run_untyped_passes = InlineWorker.run_untyped_passes

    def counted(worker: InlineWorker, function: object, enable_ssa: bool = False) -> object:
        made.append(function)
        return run_untyped_passes(worker, function, enable_ssa)

    monkeypatch.setattr(InlineWorker, "run_untyped_passes", counted)
    copied: list[ir.Block] = []
    deepcopy = copy.deepcopy

    def counted_deepcopy(value: object, memo: dict | None = None) -> object:
        if isinstance(value, ir.Block):
            copied.append(value)
        return deepcopy(value, memo)

    monkeypatch.setattr(copy, "deepcopy", counted_deepcopy)

    def scaled(x: float) -> float:
        if x > 0.0:
            return 2.0 * x
        return -x

    inlined = njit(inline="always")(scaled)

    @njit
    def three_sites(x: float) -> float:
        return inlined(x) + inlined(x - 5.0) + 10.0 * inlined(x + 1.0)

    assert three_sites(3.0) == 6.0 + 2.0 + 80.0
    assert made.count(scaled) == 1, "the callee's untyped IR was made again at a site"
    assert inline_closurecall.copy is numerics._COPYING_ONCE
    (untyped,) = (ir_ for key, ir_ in numerics._UNTYPED_IR.items() if key[0] is scaled)
    blocks = len(untyped.blocks)
    assert blocks > 1 and len(copied) == 3 * blocks, "a site copied the callee twice"


@numerics.once_a_flight
@njit
def _summed_once(x: float) -> float:
    total = 0.0
    for i in range(4):
        total += x * i
    return total


@njit
def _summed_control(x: float) -> float:
    total = 0.0
    for i in range(4):
        total += x * i
    return total


def test_a_once_a_flight_function_has_cheap_function_passes(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """numerics.once_a_flight: the function passes on the module numba lowers for such a
    function run at LLVM's level 1, on the control's (the same source, unmarked) at the
    full level; the module passes keep the full level for both (and the phase loop,
    propagator._fly_phases, is marked). Both answer alike."""
    levels: dict[str, set[int]] = {}
    in_function_passes: list[str] = []
    create_pass_builder = codegen.create_pass_builder
    optimize_functions = codegen.CPUCodeLibrary._optimize_functions

    def recorded_builder(tm: object, opt: int, **kwargs: object) -> object:
        kind = in_function_passes[-1] if in_function_passes else "module"
        levels.setdefault(kind, set()).add(opt)
        return create_pass_builder(tm, opt=opt, **kwargs)

    def recorded_functions(library: codegen.CPUCodeLibrary, ll_module: object) -> None:
        in_function_passes.append(library.name)
        try:
            optimize_functions(library, ll_module)
        finally:
            in_function_passes.pop()

    monkeypatch.setattr(codegen, "create_pass_builder", recorded_builder)
    monkeypatch.setattr(codegen.CPUCodeLibrary, "_optimize_functions", recorded_functions)
    assert _summed_once(1.5) == _summed_control(1.5) == 9.0
    assert levels["_summed_once"] == {1}, levels
    assert levels["_summed_control"] == {3}, levels
    assert levels["module"] >= {3}, levels
    for marked in (propagator._fly_phases, propagator.propagate):
        assert marked.py_func.__qualname__ in numerics.ONCE_A_FLIGHT_LIBRARIES


def test_the_liftoff_check_compiles_no_function_of_its_own() -> None:
    """problem.check_liftoff reads the pad's pressure from atmosphere_properties, which the
    flight compiles anyway, not from air_at (inlined in the flight; called from Python it
    was a compile of the whole atmosphere of its own): preparing a mission leaves air_at
    uncompiled, in a process of its own."""
    code = (
        "from launchtool.environment.atmosphere import air_at\n"
        "from pathlib import Path\n"
        "from launchtool.simulation.run import prepare\n"
        f"prepare(Path({str(MISSIONS / 'heavy_185km.yaml')!r}))\n"
        "print('air_at signatures', len(air_at.overloads))\n")
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                            text=True, check=True)
    assert "air_at signatures 0" in result.stdout, result.stdout + result.stderr
