# A healthy drive must set no DTC at all: launch, upshifts, kickdown, braking to a stop with
# downshifts, park.  Read over UDS every 100 ms, so it also holds for a TCU that sends no status
# message (CANoe.DiVa's "must not set a DTC" case).
scenario: no_dtc_drive
description: >
  Launch to about 70 km/h, kickdown, brake to a stop, P.  No DTC may be pending, confirmed or
  failed since the start, the DTC count DID stays 0 and the gear DID follows the drive.
duration_s: 20
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
  - {at_s: 8.0, pedal_pct: 100}
  - {at_s: 10.0, pedal_pct: 0}
  - {at_s: 10.5, brake_pressure_bar: 25}
  - {at_s: 17.0, selector: P}
checks:
  - name: no DTC stored during the drive
    uds_dtc: any
    status: testFailedSinceLastClear
    reported: false
    from_s: 0.3
  - name: DTC count stays 0
    uds_did: dtc_count
    stat: max
    equals: 0
    from_s: 0.3
  - name: the gear DID shows a driving gear
    uds_did: gear
    field: actual
    stat: max
    at_least: 3
    from_s: 4.0
    to_s: 10.0
  - {dtc: none}
