"""The reference TCU: a dual-clutch transmission controller that sees only CAN frames and DBCs.

It never imports the plant or the bench, so external firmware can take its place unnoticed.
:class:`TcuController` is the pure strategy (10 ms cycle, physical values in and out);
:class:`TcuNode` puts it on two python-can buses with supervision and E2E;
:func:`load_calibration` reads a vehicle's calibration (``calibrations/<name>.yaml``).
"""

from hil.tcu.calibration import TcuCalibration, load_calibration
from hil.tcu.controller import CYCLE_NS, TcuController
from hil.tcu.dtc import Dtc
from hil.tcu.node import TcuNode
from hil.tcu.values import TcuInputs, TcuOutputs, TcuState

__all__ = [
    "CYCLE_NS",
    "Dtc",
    "TcuCalibration",
    "TcuController",
    "TcuInputs",
    "TcuNode",
    "TcuOutputs",
    "TcuState",
    "load_calibration",
]
