"""Per-run random streams from one root seed (NumPy's SeedSequence spawning scheme).

Run i draws its disturbances from ``SeedSequence(seed, spawn_key=(i, 0))`` and gives its
controller ``SeedSequence(seed, spawn_key=(i, 1))``; when ``simulation.x0`` is a law (not a
point) run i draws its x₀ from ``SeedSequence(seed, spawn_key=(i, 2))``; with a measurement, its
noise v from ``SeedSequence(seed, spawn_key=(i, 3))``. Results do not
depend on how runs are chunked, batched or resumed.
"""

from __future__ import annotations

from collections.abc import Sequence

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
