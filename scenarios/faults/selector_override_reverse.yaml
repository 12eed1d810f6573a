# A corrupted but well-formed SELECTOR says R while the car drives forward at speed (valid CRC
# and counter, so E2E cannot catch it): the TCU's plausibility must refuse reverse.
scenario: selector_override_reverse
description: >
  From 5 s for 1 s the bench sends SelectorLever = R (1) at about 35 km/h.  The TCU must never
  engage reverse above its reverse speed limit: no reverse dog engagement, no backwards drive,
  and no clutch tie-up.
duration_s: 9
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: override_signal
    message: SELECTOR
    signal: SelectorLever
    value: 1
    start_s: 5.0
    duration_s: 1.0
    label: selector says R
checks:
  - name: reverse never engaged
    never: shaft1_gear == -1 or gear == -1
  - name: never driving backwards
    never: speed_kmh < -0.5
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: still moving forward after the fault
    measure: speed_kmh
    stat: min
    from_s: 5.0
    at_least: 15
  - name: UDS no DTC pending or confirmed
    uds_dtc: any
    status: pendingDTC
    reported: false
    from_s: 0.5
