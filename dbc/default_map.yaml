# Signal map of the dct-hil default configuration.
#
# Ties plant quantities (field names of plant.interface.Sensors and PlantInputs) to DBC signals,
# per bus.  A user's own DBC works with no code change: write a map like this one for it.
#
#   send:     frames the bench transmits (the plant's sensors, the driver's lever) -> TCU
#             MESSAGE: {SIGNAL: sensor_quantity}
#   receive:  frames the bench receives from the TCU
#             MESSAGE: {on_invalid: safe|hold, signals: {SIGNAL: {input: plant_input, safe: value}
#                                                         or {observe: name}}}
#             on_invalid says what the hardware does while the message is invalid (timeout,
#             counter, CRC, DLC): 'safe' applies each signal's safe value (clutch pressure decays to
#             zero, intervention released); 'hold' keeps the last valid value (forks hold).
#             A safe value may name a sensor quantity: the forks' targets become their present
#             positions, so they hold where they are.
#             'observe' signals are not actuated; they are recorded for checks (gear, DTCs).
#   e2e:      the protection profile; counter and CRC signals are found by the name patterns and
#             the data ID is read from the DBC's DataID message attribute.
version: 1
e2e:
  profile: crc8_sae_j1850
  crc_signal: "{message}_CRC"
  counter_signal: "{message}_Counter"
  data_id_attribute: DataID
buses:
  vehicle:
    dbc: vehicle.dbc
    send:
      ENG_1:
        EngineSpeed: engine_speed_rpm
        EngineTorqueActual: engine_torque_nm
        AcceleratorPedal: pedal_pct
        EngineInterventionActive: engine_intervention_active
        EngineRunning: engine_running
      ENG_2:
        EngineTorqueDemand: engine_torque_demand_nm
        EngineTorqueMax: engine_torque_max_nm
        EngineTorqueDrag: engine_torque_drag_nm
        CoolantTemp: coolant_temp_c
      SELECTOR:
        SelectorLever: selector_lever
        PaddleUp: paddle_up
        PaddleDown: paddle_down
      ESP_WHEELS:
        WheelSpeedFL: wheel_speed_fl_kmh
        WheelSpeedFR: wheel_speed_fr_kmh
        WheelSpeedRL: wheel_speed_rl_kmh
        WheelSpeedRR: wheel_speed_rr_kmh
      ESP_BRAKE:
        BrakePedalPressed: brake_pedal_pressed
        DrivingDirection: driving_direction
        BrakePressure: brake_pressure_bar
        VehicleSpeed: vehicle_speed_kmh
        LongitudinalAccel: longitudinal_accel_mps2
      IGNITION:
        Terminal15: ignition
    receive:
      TCU_ENG_REQ:
        on_invalid: safe
        signals:
          InterventionType: {input: engine_intervention, safe: 0}
          TorqueRequest: {input: engine_torque_request_nm, safe: 0.0}
      TCU_STATUS:
        on_invalid: hold
        signals:
          GearActual: {observe: tcu_gear_actual}
          GearTarget: {observe: tcu_gear_target}
          SelectorActual: {observe: tcu_selector}
          ShiftActive: {observe: tcu_shift_active}
          LimpHome: {observe: tcu_limp_home}
          TcuState: {observe: tcu_state}
          ActiveDtc: {observe: tcu_active_dtc}
          DtcCount: {observe: tcu_dtc_count}
      TCU_DISPLAY:
        on_invalid: hold
        signals:
          DisplayGear: {observe: tcu_display_gear}
  plant:
    dbc: plant_io.dbc
    send:
      MECH_SPEEDS:
        Shaft1Speed: shaft1_speed_rpm
        Shaft2Speed: shaft2_speed_rpm
        OutputSpeed: output_speed_rpm
      MECH_CLUTCH:
        Clutch1Pressure: clutch1_pressure_bar
        Clutch2Pressure: clutch2_pressure_bar
        LinePressure: line_pressure_bar
      MECH_RAILS:
        Rail1Position: rail1_position_mm
        Rail2Position: rail2_position_mm
        Rail3Position: rail3_position_mm
        Rail4Position: rail4_position_mm
      MECH_TEMPS:
        OilTemp: oil_temp_c
        Clutch1Temp: clutch1_temp_c
        Clutch2Temp: clutch2_temp_c
    receive:
      TCU_CLUTCH_CMD:
        on_invalid: safe
        signals:
          Clutch1PressureCmd: {input: clutch1_pressure_cmd_bar, safe: 0.0}
          Clutch2PressureCmd: {input: clutch2_pressure_cmd_bar, safe: 0.0}
      TCU_RAIL_CMD:
        on_invalid: safe
        signals:
          Rail1Target: {input: rail1_target_mm, safe: rail1_position_mm}
          Rail2Target: {input: rail2_target_mm, safe: rail2_position_mm}
          Rail3Target: {input: rail3_target_mm, safe: rail3_position_mm}
          Rail4Target: {input: rail4_target_mm, safe: rail4_position_mm}
