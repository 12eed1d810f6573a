# Second gear's synchroniser never completes (the fork blocks at the sync point): the TCU must
# retry, then give up with a DTC and skip 2nd (1 -> 3) instead of hanging in 1st.
scenario: sync_fail_gear2
description: >
  Rail 3 (gears 2/4) blocks at its synchroniser from t = 0.  The TCU must retry the
  preselection, raise SYNC_RAIL3_FAILED within 3 s of the launch, and reach 3rd gear
  on clutch 1 anyway, never driving in 2nd.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - actuator: sync_fail
    gear: 2
    start_s: 0.0
    label: gear 2 blocked
checks:
  - name: DTC synchroniser rail 3 failed
    dtc: SYNC_RAIL3_FAILED
    from_s: 0.0
    to_s: 4.0
  - name: second gear never drives
    never: gear == 2 or gear == 4
  - name: third gear reached
    metric: gear_3_time_s
    at_most: 8
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: UDS SYNC_RAIL3_FAILED failed and confirmed, with its snapshot
    uds_dtc: SYNC_RAIL3_FAILED
    status: [testFailed, confirmedDTC]
    from_s: 0.0
    to_s: 4.2
    snapshot: {gear.actual: [1, 1], vehicle_speed: [0, 15]}
