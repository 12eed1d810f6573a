# Reference TCU calibration for the paper's car (CONAT 2010, VW Golf 2.0 TDI DSG, DQ250 layout).
#
# What a production TCU calibration holds: gearbox geometry, the clutch characteristic, shift-rail
# positions, shift maps, launch and shift tuning, timeouts and diagnostic limits.  Speeds in the
# shift maps are vehicle speeds in km/h (from the output speed), one value per pedal breakpoint.
# The full-load upshift points sit near 3550 rpm, which reproduces the paper's full-throttle run.
name: paper_dsg

gearbox:
  ratios: {"1": 3.462, "2": 2.05, "3": 1.3, "4": 0.902, "5": 0.914, "6": 0.756, "R": 3.99}
  final_drives: {"1": 4.059, "2": 4.059, "3": 4.059, "4": 4.059, "5": 3.136, "6": 3.136, "R": 3.136}
  wheel_radius_m: 0.3

engine:
  idle_rpm: 750.0
  max_rpm: 5000.0
  inertia_kgm2: 0.15          # crank plus clutch drum, for the inertia-phase feed-forward
  stall_guard_rpm: 850.0      # below this engine speed a locked clutch is opened (or slipped)
  open_limit_rpm: 3000.0      # both clutches open: engine limited to about this by a torque request
  open_limit_gain_nm_per_rpm: 0.2

clutch:
  kiss_point_bar: 0.8
  torque_per_bar_nm: 60.0
  max_pressure_bar: 18.0       # line pressure
  lock_margin_factor: 1.3      # locked capacity = factor x |engine torque| + margin
  lock_margin_nm: 50.0
  prefill_bar: 0.6             # below the kiss point: no torque, faster response

rails:
  engaged_mm: 8.0
  engaged_threshold_mm: 6.0
  neutral_band_mm: 1.0
  sync_point_mm: 3.0

launch:
  pedal_pct: [0.0, 10.0, 30.0, 60.0, 100.0]
  target_rpm: [900.0, 1150.0, 1500.0, 2000.0, 2500.0]
  active_pedal_pct: 2.0          # above this the driver asks for a launch, below it is creep
  creep_torque_nm: 30.0
  creep_brake_torque_nm: 8.0
  speed_gain_nm_per_rpm: 0.12
  target_rate_rpm_per_s: 6000.0
  target_tau_ms: 100.0           # the engine-speed reference slows over the last 100 ms to the target
  lockup_slip_rpm: 250.0         # shaft this close to the target: the shaped lock-up starts
  lockup_ms: 400.0               # this long into the lock-up: hand over below lock_slip_rpm
  lockup_tau_ms: 100.0           # slip closes at slip / tau + lockup_rate (as the shifts' lock-up)
  lockup_rate_rpm_s: 200.0       # slip rate left when the launch clutch locks
  lockup_jerk_rpm_s2: 12000.0    # slope of the closing rate (~190 Nm/s of engine inertia torque)
  lock_slip_rpm: 40.0
  min_lock_rpm: 900.0            # shaft speed needed before the launch clutch may lock
  max_clutch_torque_nm: 400.0

traction:                         # driven-wheel slip = output speed - ESP vehicle speed
  slip_target_kmh: 1.0
  activate_slip_kmh: 2.5
  kp_nm_per_kmh: 3.0
  ki_nm_per_kmh_s: 10.0
  kd_nm_per_kmh_s: 0.3
  start_fraction: 0.8             # of the input torque when the slip is first seen
  release_rate_nm_per_s: 300.0
  min_torque_nm: 40.0

schedule:
  pedal_pct: [0.0, 20.0, 40.0, 60.0, 80.0, 90.0, 100.0]
  upshift_kmh:
    "1-2": [16.3, 16.3, 17.7, 20.9, 24.9, 27.0, 28.6]
    "2-3": [25.7, 25.7, 29.9, 35.3, 42.1, 45.5, 48.3]
    "3-4": [37.1, 38.6, 47.2, 55.7, 66.4, 71.8, 76.1]
    "4-5": [47.3, 55.6, 68.0, 80.3, 95.8, 103.5, 109.7]
    "5-6": [59.2, 71.0, 86.8, 102.6, 122.3, 132.2, 140.1]
  downshift_kmh:
    "2-1": [13.0, 13.9, 15.0, 17.8, 21.2, 22.9, 24.3]
    "3-2": [21.0, 21.8, 25.4, 30.0, 35.8, 38.7, 41.1]
    "4-3": [30.0, 32.8, 40.1, 47.3, 56.4, 61.0, 64.7]
    "5-4": [38.0, 45.4, 53.3, 63.1, 75.0, 82.9, 90.8]
    "6-5": [47.7, 54.9, 64.4, 76.3, 90.6, 100.2, 109.7]
  kickdown_pedal_pct: 95.0
  kickdown_kmh:                   # downshift lines while the pedal is past the kickdown point
    "2-1": 25.8
    "3-2": 43.5
    "4-3": 68.6
    "5-4": 98.9
    "6-5": 126.3
  sport_factor: 1.2               # S scales the shift speeds (limited by the manual rpm limits)
  manual_timeout_s: 8.0           # a paddle in D gives manual control for this long
  manual_max_rpm: 4800.0          # manual mode still upshifts here
  manual_min_rpm: 1100.0          # and downshifts here; a paddle is refused beyond the limits
  reverse_max_kmh: 4.0            # R/D engage only below this speed

shift:
  power_on_threshold_nm: 25.0     # engine torque above which a shift is power-on
  fill_ms: 20.0
  torque_phase_ms: 90.0
  release_ms: 60.0
  inertia_ms_per_1000rpm: 150.0   # inertia-phase duration per 1000 rpm of synchronisation
  min_inertia_ms: 120.0
  max_inertia_ms: 400.0
  lock_ms: 60.0
  sync_slip_rpm: 30.0
  downshift_overshoot_rpm: 40.0
  speed_gain_nm_per_rpm: 0.12
  intervention_max_fraction: 0.7  # share of the engine torque an upshift may take away
  timeout_ms: 1500.0
  max_blip_nm: 120.0
  max_pull_factor: 1.8            # power-on upshift: peak extra clutch pull / driver torque
  actuator_lead_ms: 20.0          # tuned; the clutch has 10 ms dead time + 30 ms lag, the engine 30 ms
  lockup_tau_ms: 30.0             # power-on upshift: slip rate = slip / tau + lockup_rate near the lock
  lockup_rate_rpm_s: 200.0        # slip rate left when the on-coming clutch locks
  inertia_pull_fraction: 0.3      # clutch pull beyond the driver's torque (intervention does the rest)
  inertia_pull_rate_nm_s: 500.0   # on-coming clutch torque slope in the inertia phase (~9 m/s3 in 2nd)

preselect:
  max_shaft_rpm: 5600.0           # never synchronise a gear that would spin the shaft faster
  min_shaft_rpm: 700.0            # a downshift gear is preselected only above this at the shaft
  decel_threshold_mps2: -0.3      # decelerating below this prefers the lower gear

timeouts:
  sync_ms: 450.0                  # fork not engaged after this: withdraw and retry (a 3-2 that
                                  # synchronises 2nd from 4th's speed takes ~0.43 s from the command)
  sync_retries: 3
  neutral_ms: 300.0               # fork not back in neutral after this: rail fault
  first_inputs_ms: 1000.0

diagnostics:
  pressure_min_cmd_bar: 2.0
  pressure_tolerance_bar: 1.5
  pressure_fault_ms: 250.0
  slip_fault_rpm: 150.0
  slip_fault_ms: 300.0
  line_pressure_min_bar: 8.0
  line_pressure_fault_ms: 500.0
  speed_tolerance_kmh: 6.0
  speed_tolerance_fraction: 0.1
  speed_fault_ms: 300.0
  shaft_tolerance_rpm: 250.0
  intervention_tolerance_nm: 40.0
  intervention_grace_ms: 80.0
  intervention_fault_ms: 200.0
  clutch_overtemp_c: 300.0
  heal_ms: 1000.0
  enable_delay_ms: 250.0          # monitoring starts this long after ignition on
  comm_fault_ms: 50.0             # a message must be invalid this long to set its DTC
  confirm_cycles: 1               # confirmedDTC at the first failure
  aging_cycles: 3                 # ignition cycles without failure that erase a confirmed DTC
                                  # (production TCUs use about 40; 3 keeps bench tests short)
  p2_ms: 50.0                     # UDS P2server_max
  p2_star_ms: 5000.0              # UDS P2*server_max (after 0x78 responsePending)
  s3_ms: 5000.0                   # extended session ends without a request for this long
  nv_write_ms: 120.0              # EEPROM write (0x14 clear, 0x2E write): answered with 0x78 first
