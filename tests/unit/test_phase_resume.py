"""A forward difference's perturbed flight resumed where the phase its variable steers
starts, from the point's own flight (propagate's start_phase, batch.Resume): the same
flight as the whole one, to the bit, on the sample mission's upper stage as the upper-stage
NLP flies it (after a 3DOF first-stage flight)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from launchtool.optimize.driver import _Cache
from launchtool.optimize.nlp import TrajectoryNLP
from launchtool.optimize.upper_stage import first_open_phase, upper_stage_nlp
from launchtool.simulation.batch import BatchResult, Resume, propagate_cases
from launchtool.simulation.propagator import SU_MAX_Q_ALPHA
from launchtool.simulation.run import fly, prepare
from tests.conftest import MISSIONS

PERTURBATIONS = (1e-6, -3e-4, 2e-2)  # of the variable (its scale at least)


def _upper_stage_nlp() -> TrajectoryNLP:
    problem, info = prepare(MISSIONS / "heavy_185km.yaml")[:2]
    nlp, _ = upper_stage_nlp(problem, info, fly(problem, info), first_open_phase(info.mission),
                             {})
    return nlp


@pytest.fixture(scope="module")
def nlp() -> TrajectoryNLP:
    return _upper_stage_nlp()


def _fly(nlp: TrajectoryNLP, xs: np.ndarray, resume: Resume | None = None) -> BatchResult:
    return propagate_cases(nlp.builder.cases(xs), start=nlp.handover, keep_starts=True,
                           resume=resume)


def _rows_equal(a: BatchResult, b: BatchResult, k: int) -> bool:
    """Row ``k`` of both results, every output and every phase start kept, to the bit."""
    outputs = [f.name for f in dataclasses.fields(BatchResult) if f.name != "starts"]
    assert a.starts is not None and b.starts is not None
    return (all(np.array_equal(getattr(a, name)[k], getattr(b, name)[k], equal_nan=True)
                for name in outputs)
            and all(np.array_equal(x[k], y[k], equal_nan=True)
                    for x, y in zip(a.starts, b.starts, strict=True)))


def _perturbed(nlp: TrajectoryNLP) -> tuple[np.ndarray, list[int]]:
    """The NLP's start, then every variable of a later phase than the first moved by each
    of PERTURBATIONS, and the phase each row's variable steers."""
    x0 = nlp.x_initial
    rows, phases = [x0], [nlp.handover.phase]
    for j, binding in enumerate(nlp.bindings):
        if binding.phase <= nlp.handover.phase:
            continue
        for h in PERTURBATIONS:
            x = x0.copy()
            x[j] += h * max(1.0, abs(x0[j]))
            rows.append(x)
            phases.append(binding.phase)
    return np.array(rows), phases


def test_the_sample_upper_stage_resumes_at_its_later_phases(nlp: TrajectoryNLP) -> None:
    first = nlp.handover.phase
    laws = [b.phase for b in nlp.bindings if b.kind == "law"]
    assert laws == [first, first + 1, first + 2]  # a pitch rate a phase
    assert nlp._resumable.tolist() == [p in (first + 1, first + 2)
                                       for p in range(len(nlp._resumable))]


def test_a_resumed_row_is_the_whole_flight_to_the_bit(nlp: TrajectoryNLP) -> None:
    xs, phases = _perturbed(nlp)
    whole = _fly(nlp, xs)
    # From the base flown before (its own batch), and from the base as the batch's row 0.
    base = _fly(nlp, xs[:1])
    resumed = _fly(nlp, xs, Resume(base, 0, phases))
    in_batch = _fly(nlp, xs, Resume(None, 0, phases))
    for k in range(len(xs)):
        assert _rows_equal(whole, resumed, k), k
        assert _rows_equal(whole, in_batch, k), k
    # The resumed rows took the base's earlier phases, the later ones flown: their ends
    # differ from the base's.
    assert not np.array_equal(whole.state[1], whole.state[0])


def test_a_wrong_start_carried_over_shows(nlp: TrajectoryNLP) -> None:
    """The check can fail: a resumed row does read what the base kept at its phase start
    (its placard summary so far, its state)."""
    xs, phases = _perturbed(nlp)
    whole = _fly(nlp, xs)
    k = len(xs) - 1  # the last phase's variable
    p = phases[k]
    for tamper in ("summary", "state"):
        base = _fly(nlp, xs[:1])
        assert base.starts is not None
        if tamper == "summary":
            base.starts.summary[0, p, SU_MAX_Q_ALPHA] *= 1.5  # (the max so far, from before p)
        else:
            base.starts.state[0, p, 0] = np.nextafter(base.starts.state[0, p, 0], np.inf)
        resumed = _fly(nlp, xs, Resume(base, 0, phases))
        assert _rows_equal(whole, resumed, 0)  # the base row itself is flown whole
        assert not _rows_equal(whole, resumed, k), tamper


def test_the_gradient_is_the_same_with_and_without_resuming() -> None:
    resuming = _upper_stage_nlp()
    whole = _upper_stage_nlp()
    whole._resumable[:] = False  # every perturbation flown from the hand-over
    settings = resuming.info.mission.optimization.optimizer
    z = resuming.scaled_start()
    # The point flown with its perturbations, then a point flown just before them.
    for point in (z, z * (1.0 + 1e-3)):
        caches = [_Cache(resuming, settings), _Cache(whole, settings)]
        if point is not z:
            for cache in caches:
                cache.at(point)
        got, expected = (cache.gradients(point) for cache in caches)
        for a, b in zip(got, expected, strict=True):
            assert np.array_equal(a, b)
        assert np.any(got[0] != 0.0)
