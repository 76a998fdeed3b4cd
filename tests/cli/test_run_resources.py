"""Resources checked before work (outputs/resources.py): a sample count no disk holds is
refused before anything is flown or written, with the estimate and what is free; a long
run says its estimate on its first progress line."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import launchtool.dispersions.run as dispersions_run
from launchtool.outputs.resources import free_disk_bytes, human_bytes
from tests.conftest import MISSIONS, one_start_plan, run_cli_in_process

HEAVY = MISSIONS / "heavy_185km.yaml"


@pytest.fixture(scope="module")
def plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return one_start_plan(tmp_path_factory.mktemp("plan"))


def test_a_sample_count_no_disk_holds_is_refused_before_work(tmp_path: Path) -> None:
    """10^12 samples (about 1.2 PB of dispersions.h5 at the 1205 bytes a sample measured
    once): at least 2 x 8 bytes a scalar column a sample, refused before the plan is
    optimised (no --steering: the refusal comes first)."""
    out = tmp_path / "out"
    result = run_cli_in_process("dispersions", str(HEAVY), "--samples", "1000000000000",
                                "--out", str(out))
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    match = re.fullmatch(r"error: --samples: 1000000000000 samples needs up to ([\d.]+) (\w+) "
                         r"of disk in (.+), and ([\d.]+ \w+) is free: give fewer samples or "
                         r"another --out", lines[0])
    assert match, lines[0]
    scale = {"TB": 1e12, "PB": 1e15, "EB": 1e18}[match[2]]
    # 20 scalar columns or more (the outputs alone are 16), 8 bytes each, kept twice.
    assert float(match[1]) * scale >= 2 * 8 * 20 * 1e12 and match[3] == str(out)
    assert match[4] == human_bytes(free_disk_bytes(out))
    assert not out.exists()


def test_a_long_run_says_its_estimate_first(plan: Path, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(dispersions_run, "LONG_RUN_S", 0.0)
    result = run_cli_in_process("dispersions", str(HEAVY), "--samples", "20", "--procedure",
                                "open_loop", "--steering", str(plan), "--workers", "1",
                                "--out", str(tmp_path / "out"))
    assert result.returncode == 0, result.stderr
    line = [s for s in result.stderr.splitlines() if s.startswith("20 samples: about")]
    assert len(line) == 1, result.stderr
    assert "on 1 worker(s), from the undispersed sample's" in line[0]
    assert "of disk" in line[0]


def test_availability_checks_its_draws_first(tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = run_cli_in_process("availability", str(HEAVY), "--samples", "100000000000000",
                                "--months", "1-12", "--out", str(out))
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert line.startswith("error: --samples: 1200000000000000 draws needs up to "), line
    assert "of disk in" in line and not out.exists()
