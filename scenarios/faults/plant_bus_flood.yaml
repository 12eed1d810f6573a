# A babbling node floods the plant bus with a foreign high-priority id: the TCU must ignore
# the unknown frames and keep controlling the gearbox normally.
scenario: plant_bus_flood
description: >
  From 1 s for 6 s frame id 0x001 floods the plant bus at 4 kHz (about half the bus at
  1 Mbit/s).  The TCU must not react to the unknown frames: the launch and the 1-2-3 shifts
  happen as without the flood and no DTC is raised.
duration_s: 8
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: flood
    bus: plant
    frame_id: 0x001
    rate_hz: 4000
    start_s: 1.0
    duration_s: 6.0
    label: plant bus flooded
checks:
  - dtc: none
  - name: third gear reached during the flood
    metric: gear_3_time_s
    at_most: 7
  - metric: max_shift_duration_s
    at_most: 0.6
  - name: UDS no DTC pending or confirmed
    uds_dtc: any
    status: pendingDTC
    reported: false
    from_s: 0.5
