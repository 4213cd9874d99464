"""Per-run random streams from one root seed (NumPy's SeedSequence spawning scheme).

Run i draws its disturbances from ``SeedSequence(seed, spawn_key=(i, 0))`` and gives its
controller ``SeedSequence(seed, spawn_key=(i, 1))``; when ``simulation.x0`` is a law (not a
point) run i draws its x₀ from ``SeedSequence(seed, spawn_key=(i, 2))``; with a measurement, its
noise v from ``SeedSequence(seed, spawn_key=(i, 3))``. Results do not
depend on how runs are chunked, batched or resumed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

DISTURBANCE_STREAM = 0
CONTROLLER_STREAM = 1
INITIAL_STATE_STREAM = 2
NOISE_STREAM = 3  # the measurement noise v of y = C x + v (output feedback)


def run_generator(seed: int, run: int, stream: int) -> np.random.Generator:
    """The generator of run ``run``'s stream ``stream``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(run, stream)))


class RunStreams(Sequence):
    """Lazy sequence of per-run generators (built only when a controller asks)."""

    def __init__(self, seed: int, first_run: int, count: int, stream: int) -> None:
        self.seed, self.first_run, self.count, self.stream = seed, first_run, count, stream
        self._cache: dict[int, np.random.Generator] = {}

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, i):  # noqa: ANN001, ANN204 - Sequence protocol
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self.count))]
        if i < 0:
            i += self.count
        if not 0 <= i < self.count:
            raise IndexError(i)
        if i not in self._cache:
            self._cache[i] = run_generator(self.seed, self.first_run + i, self.stream)
        return self._cache[i]


# --- many runs' streams at once --------------------------------------------------------------
# SeedSequence's hash (Melissa O'Neill's seed_seq, numpy/random/bit_generator.pyx) and
# PCG64's seeding, vectorized over runs: the state ``run_generator(seed, run, stream)``
# starts from, without building 10⁴ SeedSequence and PCG64 objects (~50 µs each).

_M32 = np.uint32
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341
_M128 = (1 << 128) - 1


def _words(x: int) -> list[int]:
    """A nonnegative int as little-endian 32-bit words (at least one), as SeedSequence."""
    out = [x & 0xFFFFFFFF]
    x >>= 32
    while x:
        out.append(x & 0xFFFFFFFF)
        x >>= 32
    return out


def pcg64_states(seed: int, runs: np.ndarray, stream: int) -> list[dict]:
    """``run_generator(seed, r, stream).bit_generator.state`` for every r of ``runs``
    (each run < 2³²); checked against numpy's own on the first run by
    :func:`draw_per_run`."""
    runs = np.asarray(runs, dtype=np.uint64)
    head = _words(int(seed))
    head += [0] * max(0, 4 - len(head))
    tail = _words(int(stream))
    entropy = [np.full(runs.size, w, dtype=_M32) for w in head]
    entropy += [runs.astype(_M32)] + [np.full(runs.size, w, dtype=_M32) for w in tail]
    hc = [_INIT_A]

    def hashmix(v: np.ndarray) -> np.ndarray:
        v = v ^ _M32(hc[0])
        hc[0] = (hc[0] * _MULT_A) & 0xFFFFFFFF
        v = v * _M32(hc[0])
        return v ^ (v >> _M32(16))

    def mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = _M32(_MIX_L) * x - _M32(_MIX_R) * y
        return r ^ (r >> _M32(16))

    with np.errstate(over="ignore"):
        pool = [hashmix(entropy[i]) for i in range(4)]
        for s in range(4):
            for d in range(4):
                if s != d:
                    pool[d] = mix(pool[d], hashmix(pool[s]))
        for s in range(4, len(entropy)):
            for d in range(4):
                pool[d] = mix(pool[d], hashmix(entropy[s]))
        h = _INIT_B
        out32 = []
        for i in range(8):  # generate_state(4, uint64)
            v = pool[i % 4] ^ _M32(h)
            h = (h * _MULT_B) & 0xFFFFFFFF
            v = v * _M32(h)
            out32.append((v ^ (v >> _M32(16))).astype(np.uint64))
    w64 = [out32[2 * k] | (out32[2 * k + 1] << np.uint64(32)) for k in range(4)]
    states = []
    for s_hi, s_lo, i_hi, i_lo in zip(*(w.tolist() for w in w64), strict=True):
        inc = ((((i_hi << 64) | i_lo) << 1) | 1) & _M128
        state = (inc + ((s_hi << 64) | s_lo)) & _M128  # srandom: step from 0, add, step
        state = (state * _PCG_MULT + inc) & _M128
        states.append({"bit_generator": "PCG64", "state": {"state": state, "inc": inc},
                       "has_uint32": 0, "uinteger": 0})
    return states


def draw_per_run(draw: Callable[[np.random.Generator], np.ndarray], seed: int,
                 first_run: int, runs: int, stream: int) -> list[np.ndarray]:
    """``[draw(run_generator(seed, first_run + i, stream)) for i < runs]``, on one
    generator whose state is set per run (the same draws; ``draw`` must not keep the
    generator). Falls back to one generator per run if numpy's seeding ever differs."""
    if runs == 0:
        return []
    states = pcg64_states(seed, np.arange(first_run, first_run + runs), stream)
    rng = run_generator(seed, first_run, stream)
    if rng.bit_generator.state != states[0] or first_run + runs > 1 << 32:
        return [draw(run_generator(seed, first_run + i, stream)) for i in range(runs)]
    out = []
    for st in states:
        rng.bit_generator.state = st
        out.append(draw(rng))
    return out
