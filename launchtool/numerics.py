"""Small compiled numeric helpers shared by every subsystem."""

from __future__ import annotations

import contextlib
import copy
import functools
import hashlib
import os
import sys
import weakref
from collections.abc import Iterator

import numpy as np
from llvmlite import binding as llvm
from numba import _dynfunc, njit, types
from numba.core import inline_closurecall, ir
from numba.core.bytecode import FunctionIdentity
from numba.core.caching import Cache, FunctionCache, IndexDataCacheFile
from numba.core.codegen import CPUCodeLibrary, JITCodeLibrary, JITCPUCodegen
from numba.core.cpu import CPUContext
from numba.core.dispatcher import Dispatcher
from numba.core.environment import lookup_environment
from numba.core.inline_closurecall import InlineWorker
from numba.core.registry import CPUDispatcher
from numba.core.runtime import nrt

# Numba's array library, loaded with the rest of its implementations when the compiler's
# context is first refreshed, imports scipy.linalg only to see whether BLAS is there for
# np.convolve and np.correlate (which this package does not compile): 0.15 s. Loaded with
# that probe failing, it uses its own loops for those two; np.dot and np.linalg in compiled
# code still find BLAS (they import it when compiled).
_BLAS_PROBE = "scipy.linalg.cython_blas"
_load_registries = CPUContext.load_additional_registries


def _load_registries_without_blas_probe(context: CPUContext) -> None:
    if "numba.np.arraymath" not in sys.modules and _BLAS_PROBE not in sys.modules:
        sys.modules[_BLAS_PROBE] = None  # type: ignore[assignment]  # import raises ImportError
        try:
            import numba.np.arraymath  # noqa: F401
        finally:
            del sys.modules[_BLAS_PROBE]
    _load_registries(context)


CPUContext.load_additional_registries = _load_registries_without_blas_probe  # type: ignore[method-assign]


# Numba refreshes its compiler's context (imports and installs every implementation it
# has: 0.2 s) before it loads a function from its cache, although the machine code it loads
# needs only the runtime's symbols. Loaded without it, a command whose functions all come
# from the cache never pays it; the first compilation of a process refreshes the context
# itself (numba's compiler does, whatever loaded before).
def _load_overload_without_refresh(cache: Cache, sig: object, target_context: CPUContext
                                   ) -> object:
    nrt.rtsys.initialize(target_context)  # the runtime the loaded code calls
    with cache._guard_against_spurious_io_errors():
        return cache._load_overload(sig, target_context)


Cache.load_overload = _load_overload_without_refresh  # type: ignore[method-assign]


# Numba's on-disk cache, made safe for several processes that write it at once.
#
# Numba keeps, per compiled function, one index file (signature -> data file name) and one
# data file per signature, named by a counter: a writer reads the index, takes the first
# unused number, writes the index back and then the data. Two processes that compile two
# signatures of one function at the same time (the dispersion workers on a first run, the
# test suite's workers, commands started side by side) both take the same number: one's
# data file replaces the other's and the index then pairs a signature with another
# signature's machine code, or one's index replaces the other's and an entry is lost.
#
# Here a data file is named by a digest of its own key, so no two signatures can share one,
# and it is written whole before the index names it; the index's read-add-write runs under
# an exclusive lock on a file beside it, so no writer drops another's entry. Loading is
# numba's own: the index, then the file it names.
try:
    import fcntl
except ImportError:  # not POSIX: the index update is not locked (an entry may be lost, and
    fcntl = None     # compiled again later; never paired with another's code)


@contextlib.contextmanager
def exclusive(lock_path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold an exclusive advisory lock on the file ``lock_path`` (created if need be) while
    the block runs: another process's block under the same file waits for it."""
    if fcntl is None:
        yield
        return
    with open(lock_path, "a+b") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)


def data_file_name(cache_file: IndexDataCacheFile, key: object) -> str:
    """The data file of ``key``: the index's base name and 20 hex digits of the key's
    pickle (the key holds the signature, the target machine and the function's bytecode)."""
    digest = hashlib.sha256(cache_file._dump(key)).hexdigest()[:20]
    return f"{cache_file._index_name.removesuffix('.nbi')}.{digest}.nbc"


def _save(cache_file: IndexDataCacheFile, key: object, data: object) -> None:
    data_name = data_file_name(cache_file, key)
    cache_file._save_data(data_name, data)  # whole (written aside, renamed) before it is named
    with exclusive(cache_file._index_path + ".lock"):
        overloads = cache_file._load_index()  # another writer's entries of this moment
        overloads[key] = data_name
        cache_file._save_index(overloads)


IndexDataCacheFile.save = _save  # type: ignore[method-assign]


class _CacheOnFirstUse:
    """A compiled function's numba cache, made when the function is first compiled or
    loaded rather than when it is defined: numba's makes its folder and probes it with a
    file for each of the package's ~140 compiled functions at import, while a command
    loads a handful (``simulate``: 8)."""

    __slots__ = ("_py_func", "_cache")

    def __init__(self, py_func: object) -> None:
        self._py_func = py_func
        self._cache: FunctionCache | None = None

    def __getattr__(self, name: str) -> object:
        if name in self.__slots__:  # unset (a copy or unpickle before __init__): no recursion
            raise AttributeError(name)
        if self._cache is None:
            self._cache = FunctionCache(self._py_func)
        return getattr(self._cache, name)


def _enable_caching_on_first_use(dispatcher: Dispatcher) -> None:
    dispatcher._cache = _CacheOnFirstUse(dispatcher.py_func)


Dispatcher.enable_caching = _enable_caching_on_first_use  # type: ignore[method-assign]


# Numba inlines an ``inline="always"`` function by running the untyped half of its compiler
# over the function's bytecode at every call site (its own inlined callees again with it),
# then copies the IR made twice: once to rename into the caller, once kept "unmutated" for
# a return value that none of numba's callers reads. Of a first run's ~26 s CPU that was
# ~4.4 s. The IR made depends on the function, the compiler's pipeline, the caller's
# declared local types and the few flags the untyped passes read, not on the options only
# lowering reads (reference counting, the wrappers, the caller's own inline option), nor
# on which of numba's per-compilation target contexts asks: it is made once a process and
# copied once at each site. Each site gets a function identity of its own, as before: its
# variables' names in the caller derive from it.
_LOWERING_FLAGS = ("nrt", "no_cfunc_wrapper", "inline", "enable_ssa")  # enable_ssa: forced off
_UNTYPED_IR: dict[tuple, object] = {}
_inline_function = InlineWorker.inline_function


class _CopyingOnce:
    """``copy`` as numba's inliner sees it: while :func:`_inline_function_made_once` inlines
    a site, a block of the cached IR is deep-copied (that copy is renamed into the caller)
    and any other block, the copy of the copy kept for no reader, is not copied."""

    def __init__(self) -> None:
        self.cached_blocks: set[int] | None = None  # ids of the blocks to copy; None: idle

    def __getattr__(self, name: str) -> object:
        return getattr(copy, name)

    def deepcopy(self, value: object, memo: dict | None = None) -> object:
        if (self.cached_blocks is not None and isinstance(value, ir.Block)
                and id(value) not in self.cached_blocks):
            return value
        return copy.deepcopy(value, memo)


_COPYING_ONCE = _CopyingOnce()
inline_closurecall.copy = _COPYING_ONCE  # type: ignore[attr-defined]


def _inline_function_made_once(worker: InlineWorker, caller_ir: object, block: object,
                               i: int, function: object, arg_typs: object = None) -> object:
    try:
        flags = {k: v for k, v in worker.flags.values().items() if k not in _LOWERING_FLAGS}
        key = (function, worker._compiler_pipeline, id(worker.typingctx),
               type(worker.targetctx), frozenset(worker.locals.items()),
               repr(sorted(flags.items())))  # numba's option records are not hashable
        hash(key)
    except TypeError:  # an unhashable local type: numba's own way
        return _inline_function(worker, caller_ir, block, i, function, arg_typs)
    untyped = _UNTYPED_IR.get(key)
    if untyped is None:
        untyped = _UNTYPED_IR[key] = worker.run_untyped_passes(function)
    else:
        worker.flags.enable_ssa = False  # as run_untyped_passes leaves the caller's flags
    site = copy.copy(untyped)  # the blocks are shared: inline_ir copies them before it edits
    site.func_id = FunctionIdentity.from_function(function)
    outer = _COPYING_ONCE.cached_blocks  # None: a site is not inlined within another's
    _COPYING_ONCE.cached_blocks = {id(b) for b in untyped.blocks.values()}
    try:
        return worker.inline_ir(caller_ir, block, i, site, function.__code__.co_freevars,
                                arg_typs=arg_typs)
    finally:
        _COPYING_ONCE.cached_blocks = outer


InlineWorker.inline_function = _inline_function_made_once  # type: ignore[method-assign]


# Numba links the machine code of every function a function calls into that function's
# module and optimises the whole module again, to let LLVM inline across them. For a
# function run once a flight (the propagator's entry, whose one call is the phase loop) that
# inlining buys nothing at run time, while optimising the whole core linked beneath it
# again was ~2.2 s of a first run's ~55 s CPU. (Lower down it may buy: the records pass
# flattened into hundreds of arguments, which an inlined call does not copy.) Such a
# library (numba names a library after its function's qualified name) is optimised alone,
# as fully as any, and linked after.
COLD_LIBRARIES: set[str] = set()
_finalize = CPUCodeLibrary.finalize
_optimize_final_module = CPUCodeLibrary._optimize_final_module


def _finalize_cold_alone(library: CPUCodeLibrary) -> None:
    if library.name in COLD_LIBRARIES and not getattr(library, "_optimised_alone", False):
        linking = library._linking_libraries
        library._linking_libraries = []
        try:
            library._optimize_final_module()  # the function's own module, before the links
        finally:
            library._linking_libraries = linking
        library._optimised_alone = True
        for linked in linking:  # linked as they are: optimised first (see _module_passes)
            _module_passes(linked)
    _finalize(library)


def _optimize_final_module_once(library: CPUCodeLibrary) -> None:
    if getattr(library, "_optimised_alone", False):
        return
    if isinstance(library, JITCodeLibrary) and _linked_only(library):
        library._module_passes_pending = True  # see _module_passes
        return
    _optimize_final_module(library)


def _module_passes(library: CPUCodeLibrary) -> None:
    """Numba's module passes on a linked-only library's module (itself and everything
    linked into it), when they have not run. They are left to its callers, which link the
    module and optimise it whole with themselves anyway; only a cold caller, which does
    not, or the library's own machine code, runs them here."""
    if getattr(library, "_module_passes_pending", False):
        library._module_passes_pending = False
        _optimize_final_module(library)
        library._shared_module = None  # numba's copy for linking, taken again


CPUCodeLibrary.finalize = _finalize_cold_alone  # type: ignore[method-assign]


# Numba runs LLVM's function passes at its full level on every module it lowers, then its
# module passes, at the full level too, on the module with everything linked into it. For
# a function whose own code runs once a flight (the phase loop: its callees, integrators
# and derivative, are the hot code, compiled apart) the first round's full level buys
# nothing: level 1 (SROA, early CSE, instruction combining: the same ~10x shrinking of
# numba's IR) leaves the full module passes the same work, ~1 s less of a first run
# (_fly_phases's 3 MB of IR). Its callees' machine code is the same to the byte.
ONCE_A_FLIGHT_LIBRARIES: set[str] = set()
ONCE_A_FLIGHT_FUNCTION_PASS_LEVEL = 1
_optimize_functions = CPUCodeLibrary._optimize_functions
_function_pass_manager = JITCPUCodegen._function_pass_manager


def _optimize_functions_by_use(library: CPUCodeLibrary, ll_module: object) -> None:
    if library.name not in ONCE_A_FLIGHT_LIBRARIES:
        _optimize_functions(library, ll_module)
        return
    codegen = library._codegen  # one compilation at a time: numba's compiler lock
    codegen._function_pass_manager = functools.partial(
        _function_pass_manager, codegen, opt=ONCE_A_FLIGHT_FUNCTION_PASS_LEVEL)
    try:
        _optimize_functions(library, ll_module)
    finally:
        del codegen._function_pass_manager


CPUCodeLibrary._optimize_functions = _optimize_functions_by_use  # type: ignore[method-assign]
CPUCodeLibrary._optimize_final_module = _optimize_final_module_once  # type: ignore[method-assign]


# Numba also makes the machine code of every library as soon as it is optimised, although
# a function called only from compiled code never runs its own: its callers run the copy
# linked into theirs. For the hot path that was ~8 s of a first run's ~50 s CPU (the core's
# machine code made once per level of the call tree). A library compiled without numba's
# Python wrapper (:func:`hot`, the overloads' implementations, numba's own helpers) is
# therefore linked only: its module kept for its callers to link, its machine code made
# only when something asks for it (an address, its object code), and numba's module passes
# left to its callers, which optimise it whole with themselves (again, before: ~4.5 s; a
# cold caller runs them on it first). Its numba cache holds its module instead of machine
# code. Its Python entry point
# (which numba makes for every compiled function) is a stub that, called all the same (a
# test), compiles a twin with a wrapper at the first call. An Environment (what compiled
# code reads of Python objects) that such a library's callers link is set in each module
# that defines it when that module's machine code is made.
_finalize_final_module = CPUCodeLibrary._finalize_final_module
_finalize_specific = JITCodeLibrary._finalize_specific
_get_pointer_to_function = JITCodeLibrary.get_pointer_to_function
_get_compiled_object = CPUCodeLibrary._get_compiled_object
_serialize_using_object_code = CPUCodeLibrary.serialize_using_object_code
_unserialize = CPUCodeLibrary._unserialize.__func__
_get_executable = CPUContext.get_executable
_set_env = JITCPUCodegen.set_env
_MACHINE_CODE_PENDING = "_launchtool_machine_code_pending"
_LINKED_ONLY_KIND = "launchtool-linked-only"  # a cache entry of an optimised module


def _pending(library: CPUCodeLibrary) -> bool:
    return getattr(library, _MACHINE_CODE_PENDING, False)


def _finalize_ir_only(library: CPUCodeLibrary) -> None:
    """Numba's ``_finalize_final_module`` without adding the module to the JIT engine."""
    library._finalize_dynamic_globals()
    library._verify_declare_only_symbols()
    library._final_module._CPUCodeLibrary__library = weakref.proxy(library)  # object hooks
    setattr(library, _MACHINE_CODE_PENDING, True)
    library._finalized = True


def _linked_only(library: CPUCodeLibrary) -> bool:
    """The library holds numba-compiled functions and no Python wrapper of its own (the
    copies it links from other libraries are not external): numba's runtime library, whose
    functions compiled code finds by name, is not one."""
    own = 0
    for function in library._final_module.functions:
        if function.is_declaration or function.linkage != llvm.Linkage.external:
            continue
        if not function.name.startswith("_ZN") or function.name.startswith("_ZN7cpython"):
            return False
        own += 1
    return own > 0


def _finalize_final_module_deferred(library: CPUCodeLibrary) -> None:
    if isinstance(library, JITCodeLibrary) and _linked_only(library):
        _finalize_ir_only(library)
    else:
        _finalize_final_module(library)


def make_machine_code(library: CPUCodeLibrary) -> None:
    """The machine code of a linked-only library, if not made yet."""
    if _pending(library):
        setattr(library, _MACHINE_CODE_PENDING, False)
        _module_passes(library)
        library._codegen._add_module(library._final_module)
        _finalize_specific(library)


def _finalize_specific_with_envs(library: JITCodeLibrary) -> None:
    _finalize_specific(library)
    for variable in library._final_module.global_variables:
        if variable.name.startswith("_ZN08NumbaEnv") and not variable.is_declaration:
            environment = lookup_environment(variable.name)
            if environment is not None:
                library.codegen.set_env(variable.name, environment)


def _get_pointer_to_function_made(library: JITCodeLibrary, name: str) -> int:
    make_machine_code(library)
    return _get_pointer_to_function(library, name)


def _get_compiled_object_made(library: CPUCodeLibrary) -> bytes:
    make_machine_code(library)
    return _get_compiled_object(library)


def _serialize_linked_only(library: CPUCodeLibrary) -> tuple:
    library._ensure_finalized()
    if _pending(library):
        return (library.name, _LINKED_ONLY_KIND,
                (library._final_module.as_bitcode(),
                 getattr(library, "_module_passes_pending", False)))
    return _serialize_using_object_code(library)


def _unserialize_linked_only(cls: type, codegen: object, state: tuple) -> CPUCodeLibrary:
    name, kind, data = state
    if kind != _LINKED_ONLY_KIND:
        return _unserialize(cls, codegen, state)
    library = codegen.create_library(name)
    library.enable_object_caching()
    bitcode, library._module_passes_pending = data
    library._final_module = llvm.parse_bitcode(bitcode)
    _finalize_ir_only(library)
    return library


class _TwinCache(FunctionCache):
    """A twin's numba cache: the function's own folder, under index and data names of its
    own (the twin's compiled code has numba's wrappers, the function's has not: one index
    would give either the other's code)."""

    def __init__(self, py_func: object) -> None:
        super().__init__(py_func)
        self._cache_file = IndexDataCacheFile(
            cache_path=self._cache_path, filename_base=f"{self._impl.filename_base}-twin",
            source_stamp=self._impl.locator.get_source_stamp())


class _TwinOnFirstCall:
    """The Python entry point of a linked-only function, compiled without numba's
    Python wrapper: at the first call from Python, a twin of the function compiled with
    one (cached beside the function's, :class:`_TwinCache`) and called from then on."""

    __slots__ = ("_key", "_twin")

    def __init__(self, key: tuple[str, str]) -> None:
        self._key = key
        self._twin: Dispatcher | None = None

    def __call__(self, *args: object, **kwargs: object) -> object:
        if self._twin is None:
            function, options = _LINKED_ONLY_FUNCTIONS[self._key]
            self._twin = CPUDispatcher(py_func=function, locals={}, targetoptions=options)
            self._twin._cache = _TwinCache(function)
            TWINS[self._key] = self._twin
        return self._twin(*args, **kwargs)


def _entry_stub(codegen: JITCPUCodegen, target: object) -> int:
    """Address of a C function of a PyCFunction's signature that calls ``target`` with the
    call's arguments (``PyObject_Call``: an exception passes through)."""
    _STUB_TARGETS.append(target)
    name = f"launchtool_first_call_stub_{len(_STUB_TARGETS)}"
    module = llvm.parse_assembly(
        "declare i8* @PyObject_Call(i8*, i8*, i8*)\n"
        f"define i8* @{name}(i8* %self, i8* %args, i8* %kws) {{\n"
        f"  %r = call i8* @PyObject_Call(i8* inttoptr (i64 {id(target)} to i8*), "
        "i8* %args, i8* %kws)\n"
        "  ret i8* %r\n}\n")
    module.triple = codegen._llvm_module.triple
    module.data_layout = codegen._llvm_module.data_layout
    codegen._engine.add_module(module)
    codegen._engine.finalize_object()
    return codegen._engine.get_function_address(name)


_STUB_TARGETS: list[object] = []  # kept alive: the stubs call them
TWINS: dict[tuple[str, str], Dispatcher] = {}  # (module, qualname): the twins made so far


def _get_executable_deferred(context: CPUContext, library: CPUCodeLibrary, fndesc: object,
                             env: object) -> object:
    library._ensure_finalized()
    if not _pending(library):
        return _get_executable(context, library, fndesc, env)
    first_call = _TwinOnFirstCall((fndesc.modname, fndesc.qualname))
    stub = _entry_stub(library.codegen, first_call)
    return _dynfunc.make_function(fndesc.lookup_module(), fndesc.qualname.split(".")[-1],
                                  f"compiled wrapper for {fndesc.qualname!r}", stub, env,
                                  (library, first_call))


def _set_env_where_defined(codegen: JITCPUCodegen, env_name: str, env: object) -> None:
    # An environment defined only in modules whose machine code is not made yet has no
    # address; it is set when one is made (_finalize_specific_with_envs).
    if codegen._engine.is_symbol_defined(env_name):
        _set_env(codegen, env_name, env)


CPUCodeLibrary._finalize_final_module = _finalize_final_module_deferred  # type: ignore[method-assign]
JITCodeLibrary._finalize_specific = _finalize_specific_with_envs  # type: ignore[method-assign]
JITCodeLibrary.get_pointer_to_function = _get_pointer_to_function_made  # type: ignore[method-assign]
CPUCodeLibrary._get_compiled_object = _get_compiled_object_made  # type: ignore[method-assign]
CPUCodeLibrary.serialize_using_object_code = _serialize_linked_only  # type: ignore[method-assign]
CPUCodeLibrary._unserialize = classmethod(_unserialize_linked_only)  # type: ignore[method-assign,assignment]
CPUContext.get_executable = _get_executable_deferred  # type: ignore[method-assign]
JITCPUCodegen.set_env = _set_env_where_defined  # type: ignore[method-assign]


# (module, qualname): the function and its options with numba's wrappers (its twin's)
_LINKED_ONLY_FUNCTIONS: dict[tuple[str, str], tuple[object, dict]] = {}


def linked_only(function):
    """``njit(cache=True)`` for a function called only from compiled code: compiled without
    numba's Python wrapper, its machine code made only when needed (see
    :func:`make_machine_code`)."""
    _LINKED_ONLY_FUNCTIONS[function.__module__, function.__qualname__] = (function, {
        "nopython": True, "boundscheck": None})
    return njit(cache=True, **_WITHOUT_WRAPPERS)(function)


def cold(dispatcher: Dispatcher) -> Dispatcher:
    """Mark a compiled function run once a flight: its module is optimised
    before the functions it calls are linked into it, not again with them (see
    :data:`COLD_LIBRARIES`), and its function passes are cheap (:func:`once_a_flight`).
    Returns the dispatcher."""
    COLD_LIBRARIES.add(dispatcher.py_func.__qualname__)
    return once_a_flight(dispatcher)


def once_a_flight(dispatcher: Dispatcher) -> Dispatcher:
    """Mark a compiled function whose own code runs once a flight (its callees' is the hot
    code): its freshly lowered module's function passes run at LLVM's level 1, its module
    passes at the full level as any (see :data:`ONCE_A_FLIGHT_LIBRARIES`). Returns the
    dispatcher."""
    ONCE_A_FLIGHT_LIBRARIES.add(dispatcher.py_func.__qualname__)
    return dispatcher


@njit(cache=True, inline="always")
def bracket(x: float, table: np.ndarray, start: int, count: int):
    """Where ``x`` falls among the abscissae ``table[0, start:start+count]``: ``(lo, hi, w)``
    for :func:`value_at`, clamped (``lo == hi``, ``w = 0``) beyond the ends.

    Tables of several configurations live back to back in one array, hence the window
    instead of slicing (a slice is a view to reference-count). One bracket serves every
    row of the table at the same abscissa.
    """
    if count == 1 or x <= table[0, start]:
        return start, start, 0.0
    last = start + count - 1
    if x >= table[0, last]:
        return last, last, 0.0
    lo = start
    hi = last
    while hi - lo > 1:  # bisection: tables are short, but wind grids are not
        mid = (lo + hi) // 2
        if table[0, mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, hi, (x - table[0, lo]) / (table[0, hi] - table[0, lo])


@njit(cache=True, inline="always")
def bracket_near(x: float, table: np.ndarray, start: int, count: int, memory: np.ndarray,
                 slot: int):
    """:func:`bracket`, found by walking from the bracket ``memory[slot]`` kept from the
    last lookup (and kept there for the next): a trajectory's consecutive lookups fall in
    the same interval or the next, so a long table costs a step or two, not a bisection.

    The interval found is the one bisection finds (the only ``lo`` with
    ``table[0, lo] <= x < table[0, lo + 1]``), so the result is the same to the bit.
    """
    if count == 1 or x <= table[0, start]:
        return start, start, 0.0
    last = start + count - 1
    if x >= table[0, last]:
        return last, last, 0.0
    if np.isnan(x):
        return bracket(x, table, start, count)
    lo = min(max(int(memory[slot]), start), last - 1)
    if table[0, lo] <= x:
        while table[0, lo + 1] <= x:  # ends before ``last``: x < table[0, last]
            lo += 1
    else:
        while table[0, lo] > x:  # ends after ``start``: x > table[0, start]
            lo -= 1
    memory[slot] = lo
    hi = lo + 1
    return lo, hi, (x - table[0, lo]) / (table[0, hi] - table[0, lo])


@njit(cache=True, inline="always")
def value_at(table: np.ndarray, row: int, lo: int, hi: int, w: float) -> float:
    """Linear interpolation of row ``row`` at a :func:`bracket`."""
    return table[row, lo] + w * (table[row, hi] - table[row, lo])


@njit(cache=True, inline="always")
def interp_table(x: float, table: np.ndarray, row: int, start: int, count: int) -> float:
    """Row ``row`` of a table whose row 0 holds the abscissae, linearly interpolated at
    ``x`` within columns ``start:start+count`` and held constant beyond the ends."""
    lo, hi, w = bracket(x, table, start, count)
    return value_at(table, row, lo, hi, w)


@njit(cache=True, inline="always")
def copy_into(destination: np.ndarray, source: np.ndarray):
    """``destination[:] = source`` for 1-D arrays as a loop (no temporaries: usable in the
    reference-count-free hot path)."""
    for i in range(source.shape[0]):
        destination[i] = source[i]


@njit(cache=True, inline="always")
def dot3(a: np.ndarray, b: np.ndarray) -> float:
    """Dot product of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def norm3(a: np.ndarray) -> float:
    """Euclidean norm of a 3-vector."""
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True, inline="always")
def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi) (floor, not %: numba's float modulo is a library call)."""
    shifted = angle_rad + np.pi
    return shifted - 2.0 * np.pi * np.floor(shifted / (2.0 * np.pi)) - np.pi


# Reference counting of arrays dominated the hot path: every call that binds a record and
# every row view bumps an atomic counter (53 % of a trajectory's CPU with the records
# already trimmed). The functions of the hot path neither allocate nor return arrays, so
# they are compiled without the runtime's reference counting: numba's private ``_nrt``
# target option. It is pinned by the numba range in pyproject.toml, and
# tests/validation/test_compiled_hot_path.py checks that the option still takes effect and
# changes no number; :data:`REFCOUNT_FREE` False falls back to ordinary (slower) compilation.
REFCOUNT_FREE = True


HOT_OPTIONS = {"_nrt": False} if REFCOUNT_FREE else {}
_CALLABLE_OPTIONS = {"nopython": True, "boundscheck": None, **HOT_OPTIONS}
# Numba's wrappers that make a compiled function callable from Python (unboxing every
# array of the records) and from C were a fifth of a first run for functions called only
# from compiled code.
_WITHOUT_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
OVERLOAD_OPTIONS = {**HOT_OPTIONS, **_WITHOUT_WRAPPERS}


class HotDispatcher(CPUDispatcher):
    """The dispatcher of :func:`hot` functions: called from compiled code with an integer or
    boolean constant (``rec_start=0``, a stage row ``K1``, ``full=True``), it compiles the
    specialisation for int64 or bool, not one per constant. Numba types a constant argument
    as its literal and compiles a specialisation for it, each as long to compile as the
    function and everything linked beneath it: the integrators were compiled twice (for
    row 0 and for a row variable), a quarter of the first run, and the derivative twice
    (with and without its derived quantities), for a branch that costs nothing at run
    time."""

    def get_call_template(self, args: tuple, kws: dict) -> tuple:
        """Numba's call template, for the arguments with constants as their variables' types."""
        return super().get_call_template(tuple(_variable_type(a) for a in args),
                                         {k: _variable_type(a) for k, a in kws.items()})


def _variable_type(argument_type: types.Type) -> types.Type:
    return (types.unliteral(argument_type)
            if isinstance(argument_type, (types.IntegerLiteral, types.BooleanLiteral))
            else argument_type)


def hot(function=None, *, from_python: bool = False):
    """``njit(cache=True)`` for a hot-path function that allocates nothing: compiled without
    reference counting (see :data:`REFCOUNT_FREE`), once for every integer and boolean
    argument (:class:`HotDispatcher`). Called only from compiled code unless
    ``from_python`` (``@hot(from_python=True)``): compiled without numba's Python wrapper
    and its machine code made only when needed (linked only: see :func:`make_machine_code`)."""
    if function is None:
        return lambda function: hot(function, from_python=from_python)
    options = dict(_CALLABLE_OPTIONS) if from_python else {**_CALLABLE_OPTIONS,
                                                           **_WITHOUT_WRAPPERS}
    dispatcher = HotDispatcher(py_func=function, locals={}, targetoptions=options)
    dispatcher.enable_caching()
    if not from_python:
        _LINKED_ONLY_FUNCTIONS[function.__module__, function.__qualname__] = (
            function, dict(_CALLABLE_OPTIONS))
    return dispatcher
