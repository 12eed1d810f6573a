# TCU map of the CAN FD example: the reference TCU's view of fdx_vehicle.arxml; the plant bus is
# the shipped one (extends).  Cycle times and E2E come from the ARXML for both maps (the bench
# checks at start-up that they agree).  Not carried by this matrix, so left out (the TCU runs
# without them, README "Your own DBC"): drag torque, driving direction, display gear and mode,
# shift flag, selector echo.
version: 1
extends: builtin:default_tcu_map.yaml
buses:
  vehicle:
    dbc: fdx_vehicle.arxml
    receive:
      EngineData_01: {EngineSpeed: engine_speed_rpm, EngineTorque: engine_torque_nm,
                      PedalPosition: pedal_pct, TorqueInterventionActive: engine_intervention_active,
                      EngineRunning: engine_running}
      EngineData_02: {TorqueDemand: engine_torque_demand_nm, TorqueMax: engine_torque_max_nm,
                      CoolantTemperature: coolant_temp_c}
      GearSelector_01: {SelectorPosition: selector_lever, PaddleUp: paddle_up, PaddleDown: paddle_down}
      WheelSpeeds_01: {WheelSpeedFL: wheel_speed_fl_kmh, WheelSpeedFR: wheel_speed_fr_kmh,
                       WheelSpeedRL: wheel_speed_rl_kmh, WheelSpeedRR: wheel_speed_rr_kmh}
      Brake_01: {BrakePedalPressed: brake_pedal_pressed, BrakePressure: brake_pressure_bar,
                 LongitudinalAcceleration: longitudinal_accel_mps2, VehicleSpeed: vehicle_speed_kmh}
      BodyControl_01: {Terminal15: ignition}
    send:
      TCU_01: {TorqueInterventionType: {field: engine_intervention, values: {None: NoRequest}},
               TorqueInterventionValue: engine_torque_request_nm}
      TCU_02: {GearActual: gear_actual, GearTarget: gear_target,
               TcuState: {field: tcu_state, values: {Init: Initialisation}},
               LimpHomeActive: limp_home, ActiveDtc: active_dtc, DtcCount: dtc_count}
