"""What the arm's sensors report: joint encoders and joint torque sensors, with their faults.

:class:`~hrisafe.models.sensing.SensingConfig` describes how badly the arm measures (torque
noise, gain, bias and resolution, encoder resolution, latency in whole samples, dropped
samples). :class:`SampledSignalSensor` is the per-tick corruption of one sampled vector signal:
a gain, an additive bias, white Gaussian noise,
quantization to a resolution, and dropped samples that hold the last reading. The latency is not
here: it is a C++ shift register (:func:`hrisafe.diagrams.sensing.delay_line`).

Random draws are counter-based: the noise and the drop decision of tick n depend only on
(seed, stream, n), so a run is reproducible whatever ran before it, and two
sensors given the same seed drop the same ticks (a dropped packet loses the state and the torque
of that sample together).
"""

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import require_in_range, require_positive, require_vector

#: Ticks of random draws made at once [-].
BLOCK = 1024
#: Stream numbers of the counter-based draws (distinct from each other).
DROP_STREAM = 1
NOISE_STREAM = 2


class _CounterDraws:
    """Blocks of draws keyed by (seed, stream, block): row n of the stream depends only on n."""

    def __init__(self, seed: int, stream: int, draw):
        self._seed = int(seed)
        self._stream = int(stream)
        self._draw = draw  # (rng, rows) -> array of ``rows`` rows
        self._index = -1
        self._block = None

    def __call__(self, tick: int):
        block, row = divmod(int(tick), BLOCK)
        if block != self._index:
            self._block = self.block(block)
            self._index = block
        return self._block[row]

    def block(self, index: int) -> np.ndarray:
        """Rows ``index * BLOCK`` to ``(index + 1) * BLOCK - 1``."""
        seq = np.random.SeedSequence([self._seed, self._stream, int(index)])
        return self._draw(np.random.Generator(np.random.PCG64(seq)), BLOCK)


def noise_draws(seed: int, size: int) -> _CounterDraws:
    """A sensor's standard normal draws, ``size`` a tick: ``draws(n)`` is tick n's row."""
    return _CounterDraws(seed, NOISE_STREAM, lambda rng, n: rng.standard_normal((n, size)))


def noise_table(seed: int, size: int, ticks: int) -> np.ndarray:
    """Rows 0 to ``ticks - 1`` of :func:`noise_draws` at once, shape (ticks, size)."""
    draws = noise_draws(seed, size)
    blocks = [draws.block(index) for index in range(-(-int(ticks) // BLOCK))]
    return np.concatenate(blocks)[: int(ticks)] if blocks else np.zeros((0, size))


def dropped_ticks(seed: int, drop_rate: float):
    """The drop decisions of a sensor: ``draws(n)`` is True if tick n's sample is lost."""
    return _CounterDraws(seed, DROP_STREAM, lambda rng, n: rng.random(n) < drop_rate)


def _quantize(x: np.ndarray, resolution: np.ndarray, mask: np.ndarray) -> None:
    """x <- resolution * round(x / resolution) where ``mask``, in place."""
    x[mask] = resolution[mask] * np.round(x[mask] / resolution[mask])


class SampledSignalSensor(LeafSystem):
    """One sampled signal as a sensor reports it: ``y_k = Q(s u_k + b + n_k)`` or, when sample k is
    dropped, the last reading ``y_{k-1}``.

    .. pydrake_system::

        name: SampledSignalSensor
        input_ports:
        - signal
        output_ports:
        - measured

    Ports:
        signal (size): the true sampled signal at tick k (units of the signal).
        measured (size): the reading at tick k (direct feedthrough; no added delay). Between
            ticks it holds that value's formula on the current input, so only read it at ticks.

    Args:
        size: length of the signal.
        noise_std: per entry (or scalar) standard deviation of white Gaussian noise, >= 0.
        scale: per entry (or scalar) gain on the true signal, finite (1: exact).
        bias: per entry (or scalar) constant offset.
        resolution: per entry (or scalar) quantum, >= 0 (0: no quantization).
        drop_rate: probability that a sample is lost, in [0, 0.5].
        seed: seed of the counter-based draws (noise and drops).
        time_step: the sampling period [s].
    """

    def __init__(
        self,
        size: int,
        *,
        noise_std=0.0,
        scale=1.0,
        bias=0.0,
        resolution=0.0,
        drop_rate: float = 0.0,
        seed: int = 0,
        time_step: float = CONTROL_PERIOD,
    ):
        super().__init__()
        self._size = int(size)
        self._noise_std = require_positive(
            "noise_std",
            require_vector("noise_std", noise_std, size, broadcast_scalar=True),
            allow_zero=True,
        )
        self._bias = require_vector("bias", bias, size, broadcast_scalar=True)
        self._scale = require_vector("scale", scale, size, broadcast_scalar=True)
        self._scaled = bool(np.any(self._scale != 1.0))
        self._resolution = require_positive(
            "resolution",
            require_vector("resolution", resolution, size, broadcast_scalar=True),
            allow_zero=True,
        )
        self._quantized = self._resolution > 0.0
        self._any_quantized = bool(self._quantized.any())
        self._noisy = bool(np.any(self._noise_std))
        self._drop_rate = float(require_in_range("drop_rate", drop_rate, lower=0.0, upper=0.5))
        self._time_step = float(require_positive("time_step", time_step))
        self._noise = noise_draws(seed, self._size)
        self._dropped = dropped_ticks(seed, self._drop_rate)
        self._y = np.zeros(self._size)
        self._in = self.DeclareVectorInputPort("signal", self._size)
        self._last = self.DeclareDiscreteState(self._size)  # the reading of the last tick
        self._has_last = self.DeclareDiscreteState(1)  # 0 until the first reading
        self._out = self.DeclareVectorOutputPort("measured", self._size, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(self._time_step, 0.0, self._update)

    def _tick(self, context: Context) -> int:
        return int(round(context.get_time() / self._time_step))

    def _reading(self, context: Context) -> np.ndarray:
        tick = self._tick(context)
        y = self._y
        if self._drop_rate > 0.0 and context.get_discrete_state(self._has_last).get_value()[0]:
            if self._dropped(tick):
                y[:] = context.get_discrete_state(self._last).get_value()
                return y
        y[:] = self._in.Eval(context)
        if self._scaled:
            y *= self._scale
        y += self._bias
        if self._noisy:
            y += self._noise_std * self._noise(tick)
        if self._any_quantized:
            _quantize(y, self._resolution, self._quantized)
        return y

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._reading(context))

    def _update(self, context: Context, discrete_state) -> None:
        # The tick's reading is the output's value: Drake's cache holds it once the loop has
        # read it this tick, so the draws and corruption are computed once a tick.
        discrete_state.set_value(self._last, self._out.Eval(context))
        discrete_state.set_value(self._has_last, [1.0])

    def get_signal_input_port(self):
        return self._in

    def get_measured_output_port(self):
        return self._out
