"""The bench: binds the plant to CAN through the signal map, with faults, supervision, recorder.

One plant step (DESIGN.md "data flow"): receive frames → faults on RX → supervision (timeout,
counter, CRC) → decode → actuator inputs → ``plant.step`` → sensors → sensor faults → for each
TX message due: encode (+counter, CRC) → faults on TX → send → recorder → nodes that share the
clock (the in-process reference TCU) → samplers (trace, metrics).

The same code path serves virtual and real time: only the injected clock differs.  The bench never
knows who is on the other side of its buses.

The package is split by job, each part behind a narrow interface, wired by :class:`Bench`
(:mod:`hil.bench.core`):

- :mod:`~hil.bench.tx`: the transmit path (periodic schedule, counters and CRCs through the
  generated packers, multiplexed pages, container PDUs, CAN FD/BRS);
- :mod:`~hil.bench.rx`: the receive path and supervision (echo matching in
  :mod:`~hil.bench.echoes`, UDS responses to the tester, decode into the plant's inputs);
- :mod:`~hil.bench.sender`: the one way a frame leaves (counts, log, silenced channels);
- fault injection: :mod:`~hil.bench.fault_schedule` (which faults, when),
  :mod:`~hil.bench.can_faults`, :mod:`~hil.bench.actuator_faults`,
  :mod:`~hil.bench.sensor_faults`, :mod:`~hil.bench.timing_faults` (delays, floods);
- :mod:`~hil.bench.safe`: the safe states of inputs whose messages or signals are invalid.
"""

from hil.bench.config import BenchConfig, frames_per_step
from hil.bench.core import Bench
from hil.bench.nodes import Node, StepObserver
from hil.bench.sender import ChannelCounts

__all__ = ["Bench", "BenchConfig", "ChannelCounts", "Node", "StepObserver", "frames_per_step"]
