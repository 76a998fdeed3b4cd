"""The reserve an optimisation of objective payload holds: the propellant margin at
insertion that the payload's maximum leaves in the final stage (docs/performance.md).

It is given in kilograms (``optimization.reserve_kg``, ``performance --reserve-kg``) or
taken from a dispersion set's report: the flight performance reserve (FPR) that
``launchtool dispersions`` established (``optimization.reserve_from``,
``performance --reserve-from``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from launchtool.config.files import resolve
from launchtool.config.loading import InputFiles, check_named_path, read_input_text
from launchtool.config.mission import Mission
from launchtool.errors import InputError


@dataclass(frozen=True)
class Reserve:
    """A reserve held and where it came from."""

    kg: float
    source: str  # "reserve_kg", or the dispersions report it is the FPR of
    report: Path | None = None  # the report read (an input file of the run)

    def describe(self) -> str:
        """``1234.5 kg (FPR of out/x/dispersions/report.json)`` for reports."""
        where = "given" if self.report is None else f"FPR of {self.report}"
        return f"{self.kg:.1f} kg ({where})"


def reserve_of_report(path: Path, source: Path | None = None, field: str = "",
                      files: InputFiles | None = None) -> Reserve:
    """The FPR a dispersions ``report.json`` established; a file that is not such a report,
    or whose reserve is not established, is one InputError naming it."""
    if source is not None:
        check_named_path(source, field, "dispersions report", path)
    text = read_input_text(path, files)
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(str(path), "", f"not JSON (line {error.lineno}): give the "
                         "report.json that launchtool dispersions wrote") from None
    block = document.get("flight_performance_reserve_kg") if isinstance(document, dict) \
        else None
    if not isinstance(block, dict) or "established" not in block:
        raise InputError(str(path), "flight_performance_reserve_kg", "missing: not a report "
                         "of launchtool dispersions")
    if not block["established"]:
        raise InputError(str(path), "flight_performance_reserve_kg", "not established "
                         f"({block.get('note', 'too few samples')}): no reserve to hold")
    value = block.get("fpr_kg")
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(
            value) or value < 0:
        raise InputError(str(path), "flight_performance_reserve_kg.fpr_kg",
                         f"must be a number >= 0, got {value!r}")
    return Reserve(float(value), "reserve_from", path)


def held_reserve(mission: Mission, mission_path: Path,
                 files: InputFiles | None = None) -> Reserve | None:
    """The reserve the mission's ``optimization`` holds (None: objective margin)."""
    settings = mission.optimization
    if settings is None or settings.objective != "payload":
        return None
    if settings.reserve_kg is not None:
        return Reserve(float(settings.reserve_kg), "reserve_kg")
    assert settings.reserve_from is not None  # the model's validator: exactly one given
    return reserve_of_report(resolve(mission_path, settings.reserve_from), mission_path,
                             "optimization.reserve_from", files)
