"""The 6DOF's sampled autopilot: blocks as state space, and one flight-computer sample.

Signal flow per channel (pitch and yaw alike, DESIGN.md 2.5 and docs/6dof.md)::

    attitude error --H1--+                       +-- delay (d samples) -- ZOH --+
    body rate -----H2----+-- sample -- u_k = g1 y1 - g2 y2 - g3 w(t) y3 -- H4 --+--> actuator
    accelerometer -H3----+

s-plane blocks are analog filters integrated with the vehicle (before the sampler; a
forward s-block sits after the ZOH); w-plane blocks are digital, the bilinear map
``w = (2/T)(z - 1)/(z + 1)`` of the sample period T, stepped once per sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from launchtool.numerics import hot

BLOCK_KIND_S = 0
BLOCK_KIND_W = 1
N_BLOCKS = 4  # attitude, rate, lass, forward
N_CHANNELS = 2  # pitch, yaw

# Per-block integer table columns
BK_KIND = 0
BK_ORDER = 1
BK_MATRIX = 2  # offset of A (order^2), then B (order), C (order) in the flat array
BK_D = 3  # index of D in the flat array
BK_STATE = 4  # offset of the channel-0 states (continuous: in y; discrete: in dstate)
BK_SIZE = 5


class Block(NamedTuple):
    """A transfer function as the vehicle file gives it: ascending powers of s (or w)."""

    numerator: Sequence[float]
    denominator: Sequence[float]
    domain: str  # "s" (analog) or "w" (digital, bilinear in the sample period)


def block_state_space(block: Block, sample_period_s: float):
    """(A, B, C, D) of a block: continuous for s-plane, discrete for w-plane."""
    from scipy import signal  # only where an autopilot is compiled: 0.4 s of import

    num = list(reversed(block.numerator))
    den = list(reversed(block.denominator))
    if block.domain == "w":
        num, den = signal.bilinear(num, den, fs=1.0 / sample_period_s)
    a, b, c, d = signal.tf2ss(num, den)
    return (np.atleast_2d(a), np.asarray(b).reshape(-1), np.asarray(c).reshape(-1),
            float(np.asarray(d).reshape(-1)[0]))


def compile_blocks(blocks: Sequence[Block], sample_period_s: float, continuous_offset: int):
    """Flat block tables of the attitude, rate, LASS and forward blocks. Continuous block
    states go into the ODE state from ``continuous_offset`` (per channel, block after
    block); discrete ones into the autopilot's discrete-state vector after its header."""
    table = np.zeros((N_BLOCKS, BK_SIZE), dtype=np.int64)
    flat: list[float] = []
    continuous = 0
    discrete = 0
    orders = []
    for i, block in enumerate(blocks):
        a, b, c, d = block_state_space(block, sample_period_s)
        n = a.shape[0] if len(block.denominator) > 1 else 0  # a pure gain has no state
        orders.append(n)
        table[i, BK_KIND] = BLOCK_KIND_W if block.domain == "w" else BLOCK_KIND_S
        table[i, BK_ORDER] = n
        table[i, BK_MATRIX] = len(flat)
        if n:
            flat += list(a.reshape(-1)) + list(b) + list(c)
        table[i, BK_D] = len(flat)
        flat.append(d)
    for i in range(N_BLOCKS):
        if table[i, BK_KIND] == BLOCK_KIND_S:
            table[i, BK_STATE] = continuous_offset + continuous
            continuous += orders[i]
        else:
            table[i, BK_STATE] = DS_HEADER + discrete
            discrete += orders[i]
    # The yaw channel's states follow the pitch channel's (same blocks).
    return table, np.array(flat, dtype=np.float64), continuous, discrete


# Discrete autopilot state: header, then each channel's discrete block states, then the
# delay line (per channel, delay_samples + 1 values).
DS_NEXT_SAMPLE = 0
DS_HELD_PITCH = 1  # command applied now (after delay, held by the ZOH)
DS_HELD_YAW = 2
DS_HEADER = 3


def delay_samples(computational_delay_s: float, sample_rate_hz: float) -> int:
    """The computational delay as whole samples (rounded up: the output waits for a tick)."""
    return int(math.ceil(computational_delay_s * sample_rate_hz - 1e-9))


@hot
def block_output(table, flat, b: int, state: np.ndarray, offset: int, u: float) -> float:
    """y = C x + D u of block ``b`` whose states start at ``state[offset]``."""
    n = table[b, BK_ORDER]
    out = flat[table[b, BK_D]] * u
    c0 = table[b, BK_MATRIX] + n * n + n
    for i in range(n):
        out += flat[c0 + i] * state[offset + i]
    return out


@hot
def block_derivative(table, flat, b: int, state: np.ndarray, offset: int, u: float,
                     out: np.ndarray, out_offset: int):
    """x' = A x + B u (continuous block) into ``out[out_offset:]``."""
    n = table[b, BK_ORDER]
    a0 = table[b, BK_MATRIX]
    b0 = a0 + n * n
    for i in range(n):
        acc = flat[b0 + i] * u
        for j in range(n):
            acc += flat[a0 + i * n + j] * state[offset + j]
        out[out_offset + i] = acc


@hot
def block_step(table, flat, b: int, state: np.ndarray, offset: int, u: float,
               scratch: np.ndarray) -> float:
    """One sample of a discrete block: returns y_k and advances x_{k+1} = A x_k + B u_k."""
    y = block_output(table, flat, b, state, offset, u)
    block_derivative(table, flat, b, state, offset, u, scratch, 0)  # A x + B u
    for i in range(table[b, BK_ORDER]):
        state[offset + i] = scratch[i]
    return y
