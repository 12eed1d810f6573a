"""The engine torque map as precomputed plain-float tables, looked up by bisect.

The paper's Table 2 starts at 5 % load; a 0 % column holding the drag (motoring) torque is added
in front of it, so pedal 0 gives drag and 0-5 % blends drag into the table.  Speed and load are
clamped at the table's edges (below 750 rpm the 750 rpm row holds).  Lookups are bilinear.

The plant's hot path reads :attr:`TorqueMap.rows`, the rises between them (:attr:`TorqueMap.rises`)
and friends directly; :meth:`TorqueMap.torque` is the readable version of the same arithmetic,
used by tests and tools.
"""

from __future__ import annotations

from bisect import bisect_right

from plant.params import EngineParams

__all__ = ["TorqueMap"]


class TorqueMap:
    """Bilinear torque map with a drag column at 0 % load."""

    __slots__ = (
        "inv_dload",
        "inv_dspeed",
        "last_load",
        "last_speed",
        "loads",
        "rises",
        "rows",
        "speeds",
    )

    def __init__(self, engine: EngineParams) -> None:
        tm = engine.torque_map
        self.speeds: list[float] = [float(s) for s in tm.speed_rpm]
        self.loads: list[float] = [0.0, *(float(x) for x in tm.load)]
        self.rows: list[list[float]] = [
            [drag_torque(engine, n), *(float(t) for t in row)]
            for n, row in zip(tm.speed_rpm, tm.torque_nm, strict=True)
        ]
        self.rises: list[list[float]] = [
            [b - a for a, b in zip(r0, r1, strict=True)]
            for r0, r1 in zip(self.rows, self.rows[1:], strict=False)
        ]
        """Per speed cell, each column's rise to the next row (``rows[i + 1] - rows[i]``)."""
        self.inv_dspeed: list[float] = [
            1.0 / (self.speeds[i + 1] - self.speeds[i]) for i in range(len(self.speeds) - 1)
        ]
        self.inv_dload: list[float] = [
            1.0 / (self.loads[j + 1] - self.loads[j]) for j in range(len(self.loads) - 1)
        ]
        self.last_speed = len(self.speeds) - 2
        self.last_load = len(self.loads) - 2

    def speed_cell(self, n_rpm: float) -> tuple[int, float]:
        """Row index and fraction (clamped to the table) for an engine speed."""
        i = bisect_right(self.speeds, n_rpm) - 1
        if i < 0:
            return 0, 0.0
        if i > self.last_speed:
            return self.last_speed, 1.0
        return i, (n_rpm - self.speeds[i]) * self.inv_dspeed[i]

    def load_cell(self, load: float) -> tuple[int, float]:
        """Column index and fraction (clamped to 0..1) for a load demand."""
        j = bisect_right(self.loads, load) - 1
        if j < 0:
            return 0, 0.0
        if j > self.last_load:
            return self.last_load, 1.0
        return j, (load - self.loads[j]) * self.inv_dload[j]

    def torque(self, n_rpm: float, load: float) -> float:
        """Crank torque at ``n_rpm`` and ``load`` (0..1), bilinear, clamped at the edges."""
        i, t = self.speed_cell(n_rpm)
        j, u = self.load_cell(load)
        r0 = self.rows[i]
        r1 = self.rows[i + 1]
        a = r0[j] + t * (r1[j] - r0[j])
        b = r0[j + 1] + t * (r1[j + 1] - r0[j + 1])
        return a + u * (b - a)

    def full_load(self, n_rpm: float) -> float:
        return self.torque(n_rpm, 1.0)

    def drag(self, n_rpm: float) -> float:
        return self.torque(n_rpm, 0.0)


def drag_torque(engine: EngineParams, n_rpm: float) -> float:
    """Motoring (drag) torque at zero load: negative, growing linearly with speed."""
    return -(engine.drag_nm + engine.drag_nm_per_krpm * n_rpm / 1000.0)
