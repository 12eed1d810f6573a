# Clutch 1 overheats (a 60 kW heat input, as after repeated hill launches): the TCU must see
# the temperature on MECH_TEMPS, raise the over-temperature DTC and keep driving (degraded).
scenario: clutch1_overheat
description: >
  From 2 s for 4 s an extra 60 kW heats clutch 1.  Once its temperature passes the TCU's
  300 degC limit, the TCU must raise CLUTCH1_OVERTEMP within 500 ms; the car keeps
  moving.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - actuator: clutch_overheat
    clutch: 1
    heat_w: 60000
    start_s: 2.0
    duration_s: 4.0
    label: clutch 1 overheats
checks:
  - name: clutch 1 really overheated
    metric: clutch1_peak_temp_c
    at_least: 300
  - name: DTC clutch 1 over-temperature within 500 ms of 300 degC
    dtc: CLUTCH1_OVERTEMP
    after: sensors.clutch1_temp_c > 300
    within_ms: 500
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: still driving
    metric: final_speed_kmh
    at_least: 30
  - name: UDS CLUTCH1_OVERTEMP failed and confirmed, with its snapshot
    uds_dtc: CLUTCH1_OVERTEMP
    status: [testFailed, confirmedDTC]
    after_fault: clutch 1 overheats
    snapshot: {gear.actual: [2, 4], clutch_temperatures.clutch1: [300, 320], clutch_temperatures.clutch2: [60, 150]}
