# The C example TCU's description (docs/tcu-description.md): what the library may rely on when it
# judges examples/c_tcu/tcu, in its own numbering.  Given with
#     hil run SCENARIO --sil unix:/tmp/tcu.sock --tcu-description examples/c_tcu/tcu_description.yaml
# tests/sil/test_c_tcu_description.py holds it to the C code (the DTC table and DIDs of tcu.c,
# the services of uds.c) and runs it.
tcu_description: 1
name: c_tcu example
# No traction control.  A missing or invalid input it needs, or an implausible output speed,
# holds the gear.  Limp home (to the end of the ignition cycle): a clutch that does not reach its
# pressure or slips, or an implausible input-shaft speed, leaves the gears of the other shaft
# (shifts on one shaft with interruption); both shafts, or the line pressure, neutral; two or more
# inputs missing at once hold the gear (LimpHome while they are missing).  A fork that does not
# engage takes its gear out of use.
capabilities: [upshift, downshift, kickdown, manual_mode, paddles, reverse, park, creep, launch,
               limp_home, engine_intervention, grade_hold]
limp_home: hold_gear
status_fields: [gear_actual, gear_target, selector_actual, shift_active, limp_home, tcu_state,
                active_dtc, dtc_count, display_gear, display_mode]
diagnostics:
  sessions: [0x01, 0x03]
  services:
    DiagnosticSessionControl: [0x01, 0x03]
    ECUReset: [0x01]
    ClearDiagnosticInformation: []
    ReadDTCInformation: [0x01, 0x02, 0x04, 0x06, 0x0A]
    ReadDataByIdentifier: []
    WriteDataByIdentifier: []
    TesterPresent: [0x00]
  timing: {p2_ms: 50, p2_star_ms: 5000, s3_ms: 5000}
  aging_cycles: 3
  status_availability_mask: 0xFF
  dtc_defaults: {confirmation: immediate, heal_ms: 200}
  dtcs:
    # per received message: missing (no frame for five cycles, at least 50 ms) and invalid
    # (frames, none with the right length, CRC and alive counter for as long)
    - {number: 0xD50187, class: ENGINE_MSG_LOST, name: U1501-87 ENG_1 missing, debounce_ms: 50, status_code: 0x0187}
    - {number: 0xD50181, class: ENGINE_MSG_LOST, name: U1501-81 ENG_1 invalid, debounce_ms: 50, status_code: 0x0181}
    - {number: 0xD50287, class: ENGINE_TORQUE_MSG_LOST, name: U1502-87 ENG_2 missing, debounce_ms: 100, status_code: 0x0287}
    - {number: 0xD50281, class: ENGINE_TORQUE_MSG_LOST, name: U1502-81 ENG_2 invalid, debounce_ms: 100, status_code: 0x0281}
    - {number: 0xD50387, class: SELECTOR_MSG_LOST, name: U1503-87 SELECTOR missing, debounce_ms: 100, status_code: 0x0387}
    - {number: 0xD50381, class: SELECTOR_MSG_LOST, name: U1503-81 SELECTOR invalid, debounce_ms: 100, status_code: 0x0381}
    - {number: 0xD50487, class: WHEEL_SPEED_MSG_LOST, name: U1504-87 ESP_WHEELS missing, debounce_ms: 50, status_code: 0x0487}
    - {number: 0xD50481, class: WHEEL_SPEED_MSG_LOST, name: U1504-81 ESP_WHEELS invalid, debounce_ms: 50, status_code: 0x0481}
    - {number: 0xD50587, class: BRAKE_MSG_LOST, name: U1505-87 ESP_BRAKE missing, debounce_ms: 100, status_code: 0x0587}
    - {number: 0xD50581, class: BRAKE_MSG_LOST, name: U1505-81 ESP_BRAKE invalid, debounce_ms: 100, status_code: 0x0581}
    - {number: 0xD51187, class: SHAFT_SPEED_MSG_LOST, name: U1511-87 MECH_SPEEDS missing, debounce_ms: 50, status_code: 0x1187}
    - {number: 0xD51181, class: SHAFT_SPEED_MSG_LOST, name: U1511-81 MECH_SPEEDS invalid, debounce_ms: 50, status_code: 0x1181}
    - {number: 0xD51287, class: CLUTCH_PRESSURE_MSG_LOST, name: U1512-87 MECH_CLUTCH missing, debounce_ms: 50, status_code: 0x1287}
    - {number: 0xD51281, class: CLUTCH_PRESSURE_MSG_LOST, name: U1512-81 MECH_CLUTCH invalid, debounce_ms: 50, status_code: 0x1281}
    - {number: 0xD51387, class: RAIL_POSITION_MSG_LOST, name: U1513-87 MECH_RAILS missing, debounce_ms: 50, status_code: 0x1387}
    - {number: 0xD51381, class: RAIL_POSITION_MSG_LOST, name: U1513-81 MECH_RAILS invalid, debounce_ms: 50, status_code: 0x1381}
    - {number: 0xD51487, class: TEMPERATURE_MSG_LOST, name: U1514-87 MECH_TEMPS missing, debounce_ms: 500, status_code: 0x1487}
    - {number: 0xD51481, class: TEMPERATURE_MSG_LOST, name: U1514-81 MECH_TEMPS invalid, debounce_ms: 500, status_code: 0x1481}
    # components: pressure 1.5 bar below a command of 2 bar or more; line below 8 bar; 300 degC
    - {number: 0x17A192, class: CLUTCH1_PRESSURE_LOW, name: P17A1-92 clutch 1 pressure, debounce_ms: 250, warning_lamp: true, status_code: 0xA192}
    - {number: 0x17A292, class: CLUTCH2_PRESSURE_LOW, name: P17A2-92 clutch 2 pressure, debounce_ms: 250, warning_lamp: true, status_code: 0xA292}
    - {number: 0x17A392, class: LINE_PRESSURE_LOW, name: P17A3-92 line pressure, debounce_ms: 500, warning_lamp: true, status_code: 0xA392}
    - {number: 0x17B198, class: CLUTCH1_OVERTEMP, name: P17B1-98 clutch 1 over temperature, debounce_ms: 100, status_code: 0xB198}
    - {number: 0x17B298, class: CLUTCH2_OVERTEMP, name: P17B2-98 clutch 2 over temperature, debounce_ms: 100, status_code: 0xB298}
    # speeds against each other (6 km/h or 10 %; shafts 250 rpm + 5 %), latched to the cycle's end
    - {number: 0x17C164, class: OUTPUT_SPEED_IMPLAUSIBLE, name: P17C1-64 output speed, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0xC164}
    - {number: 0x17C264, class: VEHICLE_SPEED_IMPLAUSIBLE, name: P17C2-64 ESP vehicle speed, debounce_ms: 300, latched: true, status_code: 0xC264}
    - {number: 0x17C364, class: SHAFT1_SPEED_IMPLAUSIBLE, name: P17C3-64 input shaft 1 speed, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0xC364}
    - {number: 0x17C464, class: SHAFT2_SPEED_IMPLAUSIBLE, name: P17C4-64 input shaft 2 speed, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0xC464}
    # a clutch commanded locked slipping more than 150 rpm; a fork not at its gear 0.6 s after
    # the command (debounce 0: the 0.6 s are the test's own time)
    - {number: 0x17A400, class: CLUTCH1_SLIP, name: P17A4-00 clutch 1 slip, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0xA400}
    - {number: 0x17A500, class: CLUTCH2_SLIP, name: P17A5-00 clutch 2 slip, debounce_ms: 300, latched: true, warning_lamp: true, status_code: 0xA500}
    - {number: 0x17D171, class: SYNC_RAIL1_FAILED, name: P17D1-71 rail 1 (gears 1/3), debounce_ms: 600, latched: true, warning_lamp: true, status_code: 0xD171}
    - {number: 0x17D271, class: SYNC_RAIL2_FAILED, name: P17D2-71 rail 2 (gears 5/R), debounce_ms: 600, latched: true, warning_lamp: true, status_code: 0xD271}
    - {number: 0x17D371, class: SYNC_RAIL3_FAILED, name: P17D3-71 rail 3 (gears 2/4), debounce_ms: 600, latched: true, warning_lamp: true, status_code: 0xD371}
    - {number: 0x17D471, class: SYNC_RAIL4_FAILED, name: P17D4-71 rail 4 (gear 6), debounce_ms: 600, latched: true, warning_lamp: true, status_code: 0xD471}
  dids:
    - name: software_version
      did: 0xF189
      fields: [{name: version, type: ascii, length: 10}]
    - name: vehicle_speed           # the ESP's vehicle speed as received (it shifts on the output speed)
      did: 0xFD10
      fields: [{name: speed, type: uint16, scale: 0.01, unit: km/h}]
    - name: engine_speed
      did: 0xFD11
      fields: [{name: speed, type: uint16, unit: rpm}]
    - name: gear
      did: 0xFD12
      fields: [{name: actual, type: bits, bits: 4}, {name: target, type: bits, bits: 4}]
    - name: clutch_temperatures
      did: 0xFD13
      fields:
        - {name: clutch1, type: int16, scale: 0.1, unit: degC}
        - {name: clutch2, type: int16, scale: 0.1, unit: degC}
    - name: clutch_kiss_points
      did: 0xFD14
      fields:
        - {name: clutch1, type: uint8, scale: 0.01, unit: bar}
        - {name: clutch2, type: uint8, scale: 0.01, unit: bar}
    - name: dtc_count
      did: 0xFD15
      fields: [{name: count, type: uint8}]
    - name: creep_torque
      role: calibration
      did: 0xFD20
      write_sessions: [0x03]
      fields: [{name: torque, type: uint8, unit: Nm, min: 0, max: 80}]
  snapshots:
    - {record: 0x20, dids: [vehicle_speed, engine_speed, gear, clutch_temperatures]}
