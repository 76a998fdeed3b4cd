"""The hot path compiled without reference counting: the private numba option that keeps
NRT calls out of the compiled core is not silently ignored (slow: it compiles the core).
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys

import pytest

from launchtool.simulation import propagator
from launchtool.simulation.run import fly, prepare
from tests.conftest import REPO
from tests.unit.test_compiled_core import HEAVY

HOT_FUNCTIONS = ("derivative", "rk4_step", "integrate_phase", "_fly_phases")


#: Compiled functions only a rigid body or a guided phase flies: a 3DOF flight of a mission
#: without a guided phase must compile none of them (propagator's fly_6dof_phase and
#: fly_guided_phase gates).
UNFLOWN_IN_3DOF = (
    ("launchtool.simulation.propagator", "integrate_phase_6dof"),
    ("launchtool.simulation.propagator", "integrate_guided_phase"),
    ("launchtool.simulation.propagator", "guided_stages"),
    ("launchtool.dynamics.rigid_body", "evaluate_6dof"),
    ("launchtool.dynamics.rigid_body", "autopilot_sample"),
    ("launchtool.guidance.peg", "engage"),
    ("launchtool.guidance.peg", "peg_cycle"),
)
#: numerics.cold functions (their modules optimised before the callees are linked).
COLD_FUNCTIONS = ("propagate",)


def compiled_core() -> dict | None:
    """Fly the sample mission in 3DOF and say how its core compiled: of each hot function
    and of the control (``propagate``, which allocates the flight's arrays), whether its
    machine code calls NRT_incref/NRT_decref; which of :data:`UNFLOWN_IN_3DOF` compiled;
    and of the cold functions and ``integrate_phase``, whether their modules were optimised
    alone. None when the code came from numba's cache, whose machine code cannot be
    inspected (numba keeps no IR of cached functions)."""
    problem, info, _ = prepare(HEAVY)
    fly(problem, info, record=False)  # compiles (or loads) every specialisation
    if propagator.propagate.stats.cache_hits:
        return None
    counted = {}
    for name in (*HOT_FUNCTIONS, "propagate"):
        function = getattr(propagator, name)
        assert function.signatures, name
        counted[name] = any("NRT_incref" in ir or "NRT_decref" in ir
                            for ir in (function.inspect_llvm(s) for s in function.signatures))
    unflown = [f"{module}.{name}" for module, name in UNFLOWN_IN_3DOF
               if getattr(importlib.import_module(module), name).signatures]
    alone = {name: [bool(getattr(overload.library, "_optimised_alone", False))
                    for overload in getattr(propagator, name).overloads.values()]
             for name in (*COLD_FUNCTIONS, "integrate_phase")}
    return {"counted": counted, "unflown_compiled": unflown, "optimised_alone": alone}


@pytest.fixture(scope="module")
def core(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """:func:`compiled_core`; with a warm cache, from a subprocess that compiles the core
    afresh with an empty cache of its own."""
    found = compiled_core()
    if found is None:
        script = ("import json; "
                  "from tests.validation.test_compiled_hot_path import compiled_core; "
                  "print(json.dumps(compiled_core()))")
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path_factory.mktemp("numba")),
               "PYTHONPATH": str(REPO)}
        result = subprocess.run([sys.executable, "-c", script], cwd=REPO, env=env,
                                capture_output=True, text=True, timeout=1800)
        assert result.returncode == 0, result.stderr
        found = json.loads(result.stdout.splitlines()[-1])
    assert found is not None
    return found


@pytest.mark.slow  # when the cache is warm it compiles the core afresh in a subprocess
def test_hot_path_is_compiled_without_reference_counting(core: dict) -> None:
    """The private `_nrt` option must still take effect: the hot functions' machine code
    calls no NRT_incref/NRT_decref, while an ordinary compiled function that binds a record
    does (so the check can fail). Cached code cannot be inspected, so with a warm cache the
    check compiles the core in a subprocess with an empty cache of its own."""
    counted = core["counted"]
    for name in HOT_FUNCTIONS:
        assert not counted[name], f"{name} calls the reference-counting runtime"
    assert counted["propagate"], "the control shows no reference counting: the check is blind"


@pytest.mark.slow  # shares the compile above
def test_a_3dof_flight_compiles_only_what_it_flies(core: dict) -> None:
    """A 3DOF flight of a mission without a guided phase compiles none of the 6DOF's or the
    guidance's functions; the propagator's entry is optimised before its callees are linked
    (numerics.cold), the integrator as numba does (the control)."""
    assert core["unflown_compiled"] == []
    alone = core["optimised_alone"]
    for name in COLD_FUNCTIONS:
        assert alone[name] and all(alone[name]), name
    assert alone["integrate_phase"] == [False], "the control was optimised alone: blind check"
