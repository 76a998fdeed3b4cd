"""Numba's cache written by several processes at once (launchtool/numerics.py): every
signature loads its own machine code, and no writer loses another's entry."""

from __future__ import annotations

import multiprocessing
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from numba.core.caching import IndexDataCacheFile

from launchtool import numerics  # noqa: F401  (installs the cache's writer)
from tests.conftest import REPO

WRITERS = 4
KEYS_PER_WRITER = 60


def _index(folder: Path) -> IndexDataCacheFile:
    return IndexDataCacheFile(cache_path=str(folder), filename_base="f-1.py311",
                              source_stamp=(1.0, 2))


def _write_keys(folder: str, writer: int, start: multiprocessing.synchronize.Barrier) -> None:
    cache_file = _index(Path(folder))
    start.wait()
    for number in range(KEYS_PER_WRITER):
        cache_file.save(("signature", writer, number), ("code of", writer, number))


@pytest.mark.slow  # four processes start
def test_writers_at_once_keep_every_entry_with_its_own_data(tmp_path: Path) -> None:
    """Four processes save 60 keys each into one index at the same moment: numba's own
    writer numbers the data files from the index it read, so writers reuse each other's
    numbers (one signature then loads another's code) and drop each other's entries."""
    context = multiprocessing.get_context("spawn")
    start = context.Barrier(WRITERS)
    writers = [context.Process(target=_write_keys, args=(str(tmp_path), writer, start))
               for writer in range(WRITERS)]
    for process in writers:
        process.start()
    for process in writers:
        process.join(timeout=120)
        assert process.exitcode == 0
    cache_file = _index(tmp_path)
    for writer in range(WRITERS):
        for number in range(KEYS_PER_WRITER):
            assert cache_file.load(("signature", writer, number)) == ("code of", writer, number)
    assert len(list(tmp_path.glob("*.nbc"))) == WRITERS * KEYS_PER_WRITER


COMPILED = textwrap.dedent("""
    from numba import njit

    @njit(cache=True)
    def twice(x):
        return x + x
""")


LINKED = textwrap.dedent("""
    from numba import njit
    from launchtool.numerics import hot

    @hot
    def leaf(x):
        return x * x + 1.0

    @njit(cache=True)
    def first(x):
        return leaf(x) + 1.0

    @njit(cache=True)
    def second(x):
        return leaf(x) - 1.0
""")


@pytest.mark.slow  # two processes start and compile
def test_a_linked_only_function_is_cached_as_its_module(tmp_path: Path) -> None:
    """A hot function (no machine code of its own: numerics.LINKED_ONLY) is cached as its
    optimised module; a later process loads it from the cache to link it into a caller it
    compiles, and to call it from Python."""
    (tmp_path / "linked_leaf.py").write_text(LINKED)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join((str(REPO), str(tmp_path)))}
    compile_first = "from linked_leaf import first; print(first(2.0))"
    done = subprocess.run([sys.executable, "-c", compile_first], env=env, capture_output=True,
                          text=True, timeout=300, check=True)
    assert done.stdout.split() == ["6.0"]
    load_leaf = ("from linked_leaf import leaf, second; print(second(3.0), leaf(0.5), "
                 "sum(leaf.stats.cache_hits.values()), sum(second.stats.cache_misses.values()))")
    loaded = subprocess.run([sys.executable, "-c", load_leaf], env=env, capture_output=True,
                            text=True, timeout=300, check=True)
    assert loaded.stdout.split() == ["9.0", "1.25", "1", "1"]
    # Its twin (with numba's wrappers, for the call from Python) was cached under names of
    # its own: a third process loads it, compiling nothing.
    load_twin = ("from launchtool import numerics; from linked_leaf import leaf; "
                 "print(leaf(0.5), sum(numerics.TWINS['linked_leaf', 'leaf'].stats"
                 ".cache_hits.values()), sum(numerics.TWINS['linked_leaf', 'leaf'].stats"
                 ".cache_misses.values()))")
    twin = subprocess.run([sys.executable, "-c", load_twin], env=env, capture_output=True,
                          text=True, timeout=300, check=True)
    assert twin.stdout.split() == ["1.25", "1", "0"]


@pytest.mark.slow  # three processes start and two compile
def test_two_processes_compiling_one_function_share_its_cache(tmp_path: Path) -> None:
    """Two processes compile two signatures of one cached function into one cache at the
    same time; a third loads both from it, each with its own code."""
    (tmp_path / "compiled_twice.py").write_text(COMPILED)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join((str(REPO), str(tmp_path)))}
    compile_one = "import launchtool.numerics; from compiled_twice import twice; print(twice({}))"
    compiling = [subprocess.Popen([sys.executable, "-c", compile_one.format(argument)],
                                  env=env, stdout=subprocess.PIPE, text=True)
                 for argument in ("2", "1.25")]
    assert [process.communicate(timeout=300)[0].strip() for process in compiling] == ["4",
                                                                                     "2.5"]
    load_both = ("import launchtool.numerics; from compiled_twice import twice; "
                 "print(twice(3), twice(0.75), sum(twice.stats.cache_hits.values()))")
    loaded = subprocess.run([sys.executable, "-c", load_both], env=env, capture_output=True,
                            text=True, timeout=300, check=True)
    assert loaded.stdout.split() == ["6", "1.5", "2"]
    names = sorted(path.name for path in (tmp_path / "cache").rglob("*.nbc"))
    named_by_key = r"compiled_twice\.twice-\d+\.py\d+\.[0-9a-f]{20}\.nbc"
    assert len(names) == 2 and all(re.fullmatch(named_by_key, name) for name in names), names
