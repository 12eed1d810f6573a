# TCU signal map of the dct-hil foreign-DBC example: the reference TCU's view of mqb_vehicle.dbc
# (bus vehicle) and mqb_mechatronik.dbc (bus plant).  Same fields as
# hil/tcu/default_tcu_map.yaml; the E2E settings match the bench map mqb_map.yaml.
# The multiplexed Mech_Messwerte_01 is not read: its values come from the plain messages.
version: 1
e2e:
  profile: vw_crc8_h2f
  crc_signal: "{message}_CRC"
  counter_signal: "{message}_BZ"
  data_id_attribute: E2E_DataID
buses:
  vehicle:
    receive:
      Motor_20:
        MO_Drehzahl: engine_speed_rpm
        MO_Ist_Moment: engine_torque_nm
        MO_Fahrpedalrohwert: pedal_pct
        MO_Eingriff_aktiv: engine_intervention_active
        MO_Motor_laeuft: engine_running
      Motor_11:
        MO_Moment_Wunsch: engine_torque_demand_nm
        MO_Moment_Max: engine_torque_max_nm
        MO_Schleppmoment: engine_torque_drag_nm
        MO_Kuehlmittel_Temp: coolant_temp_c
      Waehlhebel_04:
        WH_Position: selector_lever
        WH_Tip_Plus: paddle_up
        WH_Tip_Minus: paddle_down
      ESP_19:
        ESP_VL_Radgeschw: wheel_speed_fl_kmh
        ESP_VR_Radgeschw: wheel_speed_fr_kmh
        ESP_HL_Radgeschw: wheel_speed_rl_kmh
        ESP_HR_Radgeschw: wheel_speed_rr_kmh
      ESP_21:
        ESP_Fahrer_bremst: brake_pedal_pressed
        ESP_Fahrtrichtung: driving_direction
        ESP_Bremsdruck: brake_pressure_bar
        ESP_v_Signal: vehicle_speed_kmh
        ESP_Laengsbeschl: longitudinal_accel_mps2
    send:
      Getriebe_13:
        GE_Eingriff_Art: engine_intervention
        GE_Moment_Anf: engine_torque_request_nm
      Getriebe_11:
        GE_Gang_Ist: gear_actual
        GE_Gang_Ziel: gear_target
        GE_WH_Status: selector_actual
        GE_Schaltung_aktiv: shift_active
        GE_Notlauf: limp_home
        GE_Zustand: tcu_state
        GE_Fehlercode: active_dtc
        GE_Fehleranzahl: dtc_count
      Getriebe_14:
        GE_Anzeige_Gang: display_gear
        GE_Anzeige_Modus: display_mode
  plant:
    receive:
      Mech_Drehzahlen_01:
        MX_n_Welle1: shaft1_speed_rpm
        MX_n_Welle2: shaft2_speed_rpm
        MX_n_Abtrieb: output_speed_rpm
      Mech_Druecke_01:
        MX_p_K1: clutch1_pressure_bar
        MX_p_K2: clutch2_pressure_bar
        MX_p_System: line_pressure_bar
      Mech_Schaltstangen_01:
        MX_s_Stange1: rail1_position_mm
        MX_s_Stange2: rail2_position_mm
        MX_s_Stange3: rail3_position_mm
        MX_s_Stange4: rail4_position_mm
      Mech_Temperaturen_01:
        MX_T_Oel: oil_temp_c
        MX_T_K1: clutch1_temp_c
        MX_T_K2: clutch2_temp_c
    send:
      Mech_Kupplung_Soll_01:
        MX_p_K1_Soll: clutch1_pressure_cmd_bar
        MX_p_K2_Soll: clutch2_pressure_cmd_bar
      Mech_Schaltstangen_Soll_01:
        MX_s_Stange1_Soll: rail1_target_mm
        MX_s_Stange2_Soll: rail2_target_mm
        MX_s_Stange3_Soll: rail3_target_mm
        MX_s_Stange4_Soll: rail4_target_mm
