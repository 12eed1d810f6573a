# MECH_RAILS repeats one frame unchanged (counter and CRC included): a stuck gateway buffer.
# The TCU must reject the repeated counter, report the fork positions lost and hold its gear.
scenario: rails_freeze_payload
description: >
  From 3 s for 2 s the bench repeats the last MECH_RAILS payload.  The TCU must raise
  RAIL_POSITION_MSG_LOST within 100 ms and request no shift while it lasts.
duration_s: 9
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: freeze_payload
    message: MECH_RAILS
    start_s: 3.0
    duration_s: 2.0
    label: rail frames frozen
checks:
  - name: DTC rail position message lost
    dtc: RAIL_POSITION_MSG_LOST
    after_fault: rail frames frozen
    reaction_ms: 50
  - name: no shift while the fork positions are unknown
    measure: tcu_gear_target
    stat: range
    during_fault: rail frames frozen
    skip_ms: 100
    equals: 0
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: UDS RAIL_POSITION_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: RAIL_POSITION_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: rail frames frozen
    reaction_ms: 150
    poll_ms: 20
    snapshot: {vehicle_speed: [15, 30], gear.actual: [1, 2]}
  - name: UDS RAIL_POSITION_MSG_LOST healed, still stored
    uds_dtc: RAIL_POSITION_MSG_LOST
    status: testFailed
    reported: false
    after_heal: rail frames frozen
    reaction_ms: 500
  - name: UDS RAIL_POSITION_MSG_LOST stays confirmed after healing
    uds_dtc: RAIL_POSITION_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: rail frames frozen
    reaction_ms: 500
