# Signal map of the CAN FD example: the bench on a vehicle bus described by an AUTOSAR system
# description (fdx_vehicle.arxml, loaded unmodified) and the shipped mechatronic bus.
#
# What the ARXML gives and this map therefore does not repeat: the bus is CAN FD (500 kbit/s,
# data phase 2 Mbit/s), cycle times, units, value tables, and the E2E protection of every
# message (profile 5 with a 16-bit data ID, profile 4 with a 32-bit one: CRC, counter and the
# profile 4 length and data ID fields found and checked by the bench).
# What it says: which signal carries which quantity; the TCU state "Initialisation" is the
# bench's Init; "NoRequest" is no intervention; TorqueFriction has no quantity of the bench's (sent as 0 Nm).
# WheelSpeeds_01 and Brake_01 travel in the container PDU Chassis_Container_01: named like any
# message, each goes in a container frame of its own and is supervised on its own.  The comfort
# container is not used.
version: 1
extends: builtin:default_map.yaml
buses:
  vehicle:
    dbc: fdx_vehicle.arxml
    send:
      EngineData_01:
        EngineSpeed: engine_speed_rpm
        EngineTorque: engine_torque_nm
        PedalPosition: pedal_pct
        TorqueInterventionActive: engine_intervention_active
        EngineRunning: engine_running
      EngineData_02:
        TorqueDemand: engine_torque_demand_nm
        TorqueMax: engine_torque_max_nm
        TorqueFriction: {constant: 0}
        CoolantTemperature: coolant_temp_c
      GearSelector_01:
        SelectorPosition: selector_lever
        PaddleUp: paddle_up
        PaddleDown: paddle_down
      WheelSpeeds_01:
        WheelSpeedFL: wheel_speed_fl_kmh
        WheelSpeedFR: wheel_speed_fr_kmh
        WheelSpeedRL: wheel_speed_rl_kmh
        WheelSpeedRR: wheel_speed_rr_kmh
      Brake_01:
        BrakePedalPressed: brake_pedal_pressed
        BrakePressure: brake_pressure_bar
        LongitudinalAcceleration: longitudinal_accel_mps2
        VehicleSpeed: vehicle_speed_kmh
      BodyControl_01:
        Terminal15: ignition
    receive:
      TCU_01:
        on_invalid: safe
        signals:
          TorqueInterventionType: {input: engine_intervention, safe: 0, values: {None: NoRequest}}
          TorqueInterventionValue: {input: engine_torque_request_nm, safe: 0.0}
      TCU_02:
        on_invalid: hold
        signals:
          GearActual: {observe: tcu_gear_actual}
          GearTarget: {observe: tcu_gear_target}
          TcuState: {observe: tcu_state, values: {Init: Initialisation}}
          LimpHomeActive: {observe: tcu_limp_home}
          ActiveDtc: {observe: tcu_active_dtc}
          DtcCount: {observe: tcu_dtc_count}
