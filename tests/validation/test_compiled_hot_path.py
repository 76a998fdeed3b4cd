"""The hot path compiled without reference counting: the private numba option that keeps
NRT calls out of the compiled core is not silently ignored.

The check reads the LLVM IR that the flight runs: the module numba keeps, for linking, of
`propagate`'s library, which holds every function linked into it. Numba keeps that module
whether it compiled the library in this process or loaded it from its cache (it keeps no
inspectable IR of a cached function's own dispatcher), so the check needs no compilation of
its own.
"""

from __future__ import annotations

import re

import numba

from launchtool.simulation import propagator
from launchtool.simulation.run import fly, prepare
from tests.unit.test_compiled_core import HEAVY

# derivative is inlined into rk4_step by LLVM: where it has no definition of its own, its
# code is checked as part of its caller's.
HOT_FUNCTIONS = ("derivative", "rk4_step", "integrate_phase", "_fly_phases")
CALLERS_OF_INLINED = {"derivative": "rk4_step"}
#: Compiled functions only a rigid body or a guided phase flies: a 3DOF flight of a mission
#: without a guided phase must link none of them (propagator's fly_6dof_phase and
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
DEFINITION = re.compile(r"^define [^\n]*?@\"?([^\s(\"]+)\"?\(.*?^}$", re.M | re.S)
REFERENCE_COUNTING = re.compile(r"call void @NRT_(?:incref|decref)\(")


def mangled_prefix(module: str, name: str) -> str:
    """The start of a compiled function's mangled name: its module's and its own name
    parts, each after its length (`_ZN10launchtool10simulation10propagator8rk4_stepB`)."""
    parts = [*module.split("."), name]
    return "_ZN" + "".join(f"{len(part)}{part}" for part in parts) + "B"


def linked_definitions() -> dict[str, list[str]]:
    """Fly the sample mission unrecorded in 3DOF; the definitions (by mangled name) in the
    module linked into that flight's ``propagate``."""
    problem, info, _ = prepare(HEAVY)
    fly(problem, info, record=False)  # compiles (or loads) every specialisation
    # This process may have flown other models too (another propagate each): this one's.
    modules = [str(propagator.propagate.overloads[signature].library._shared_module)
               for signature in propagator.propagate.signatures
               if signature[0] == numba.typeof(problem)]
    assert modules, "no compiled propagate"
    bodies: dict[str, list[str]] = {}
    for module in modules:
        for match in DEFINITION.finditer(module):
            bodies.setdefault(match.group(1), []).append(match.group(0))
    return bodies


def defined(bodies: dict[str, list[str]], module: str, name: str) -> list[str]:
    """The bodies of ``module.name``'s definitions among ``bodies``."""
    prefix = mangled_prefix(module, name)
    return [body for mangled, texts in bodies.items() if mangled.startswith(prefix)
            for body in texts]


def reference_counting() -> dict[str, bool | None]:
    """Of each hot function and of the control (``propagate``, which allocates the flight's
    arrays), whether its definitions in the 3DOF flight's linked module call
    NRT_incref/NRT_decref; None for a function with no definition of its own there
    (inlined into its callers)."""
    bodies = linked_definitions()
    counted: dict[str, bool | None] = {}
    for name in (*HOT_FUNCTIONS, "propagate"):
        found = defined(bodies, propagator.__name__, name)
        counted[name] = (any(REFERENCE_COUNTING.search(body) for body in found) if found
                         else None)
    return counted


def test_hot_path_is_compiled_without_reference_counting() -> None:
    """The private `_nrt` option must still take effect: the hot functions' machine code
    calls no NRT_incref/NRT_decref, while the control that allocates does (so the check can
    fail)."""
    counted = reference_counting()
    for name in HOT_FUNCTIONS:
        if counted[name] is None:  # inlined: its caller, checked, holds its code
            assert counted[CALLERS_OF_INLINED[name]] is not None, f"{name} found nowhere"
        assert not counted[name], f"{name} calls the reference-counting runtime"
    assert counted["propagate"], "the control shows no reference counting: the check is blind"


def test_a_3dof_flight_links_only_what_it_flies() -> None:
    """A 3DOF flight of a mission without a guided phase links none of the 6DOF's or the
    guidance's functions (their gates compile stubs), while it does link the point-mass
    phase integrator (the control)."""
    bodies = linked_definitions()
    assert defined(bodies, propagator.__name__, "integrate_phase"), "blind check"
    linked = [f"{module}.{name}" for module, name in UNFLOWN_IN_3DOF
              if defined(bodies, module, name)]
    assert linked == []
