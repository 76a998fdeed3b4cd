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

from launchtool.simulation import propagator
from launchtool.simulation.run import fly, prepare
from tests.unit.test_compiled_core import HEAVY

# derivative is inlined into rk4_step by LLVM: where it has no definition of its own, its
# code is checked as part of its caller's.
HOT_FUNCTIONS = ("derivative", "rk4_step", "integrate_phase", "_fly_phases")
CALLERS_OF_INLINED = {"derivative": "rk4_step"}
DEFINITION = re.compile(r"^define [^\n]*?@\"?([^\s(\"]+)\"?\(.*?^}$", re.M | re.S)
REFERENCE_COUNTING = re.compile(r"call void @NRT_(?:incref|decref)\(")


def mangled_prefix(function: object) -> str:
    """The start of a compiled function's mangled name: its module's and its own name
    parts, each after its length (`_ZN10launchtool10simulation10propagator8rk4_stepB`)."""
    parts = [*function.py_func.__module__.split("."), function.py_func.__name__]
    return "_ZN" + "".join(f"{len(part)}{part}" for part in parts) + "B"


def reference_counting() -> dict[str, bool | None]:
    """Fly the sample mission unrecorded and say, of each hot function and of the control
    (``propagate``, which allocates the flight's arrays), whether its definitions in the
    flight's linked module call NRT_incref/NRT_decref; None for a function with no
    definition of its own there (inlined into its callers)."""
    problem, info, _ = prepare(HEAVY)
    fly(problem, info, record=False)  # compiles (or loads) every specialisation
    modules = [str(propagator.propagate.overloads[signature].library._shared_module)
               for signature in propagator.propagate.signatures]
    assert modules, "no compiled propagate"
    bodies: dict[str, list[str]] = {}
    for module in modules:
        for match in DEFINITION.finditer(module):
            bodies.setdefault(match.group(1), []).append(match.group(0))
    counted: dict[str, bool | None] = {}
    for name in (*HOT_FUNCTIONS, "propagate"):
        prefix = mangled_prefix(getattr(propagator, name))
        found = [body for mangled, texts in bodies.items() if mangled.startswith(prefix)
                 for body in texts]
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
