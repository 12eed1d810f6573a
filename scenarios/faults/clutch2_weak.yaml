# Clutch 2 has lost 60 % of its torque capacity (worn lining, weak actuator): after the 1-2
# shift it slips although commanded locked.  The TCU must detect the slip, stop using the even
# shaft and limp home on the odd gears.
scenario: clutch2_weak
description: >
  From t = 0 clutch 2 transmits at most 40 % of its nominal capacity.  The TCU must raise
  CLUTCH2_SLIP or CLUTCH2_PRESSURE_LOW within 1.5 s of the first 1-2 shift, go to
  limp home and drive on the odd shaft (clutch 1) afterwards.
duration_s: 12
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 60}
faults:
  - actuator: clutch_weak
    clutch: 2
    factor: 0.4
    start_s: 0.0
    label: clutch 2 weak
checks:
  - name: DTC clutch 2 slip
    dtc: [CLUTCH2_SLIP, CLUTCH2_PRESSURE_LOW]
    from_s: 1.0
    to_s: 6.0
  - name: limp home
    eventually: tcu_limp_home == 1
    requires: [limp_home: [hold_gear, fixed_gear]]   # a limp home that keeps driving
    from_s: 1.0
    to_s: 6.0
  - name: drives on the odd shaft at the end
    always: gear == 1 or gear == 3 or gear == 5
    from_s: 10.0
  - name: clutch 2 cool enough
    metric: clutch2_peak_temp_c
    at_most: 250
  - name: UDS CLUTCH2_SLIP failed and confirmed, with its snapshot
    uds_dtc: CLUTCH2_SLIP
    status: [testFailed, confirmedDTC]
    from_s: 0.0
    snapshot: {gear.actual: [2, 2], engine_speed: [2500, 5200], vehicle_speed: [15, 45]}
