# Manual shifting with the paddles in D: each up-paddle moves up one gear, a down-paddle moves
# down one; the TCU must follow each pull and hold the manual gear in between (no automatic
# upshift below the rpm limit).  An up-pull finds its gear preselected and takes a shift
# (0.6 s allowed); the down-pull while accelerating finds 4th preselected, so 2nd must first
# be synchronised on the idle shaft (about 0.43 s: the cone's torque builds and releases along
# the plant's force profile, issue 28) before the shift: 0.9 s allowed.
scenario: manual_up_down
description: >
  An up-pull at rest (0.5 s) selects manual mode (the gear change itself is refused: 2nd would
  lug the engine).  Launch at 40 % pedal; 1st is held (no automatic upshift in manual mode);
  pull up at 3.0 s (1->2) and 5.0 s (2->3), ease to 20 % at 7.5 s, pull down at 8.0 s (3->2).
  Each up-pull must give the requested gear within 0.6 s, the down-pull within 0.9 s; no other
  shift; no DTC.
duration_s: 11
requires: [manual_mode, paddles]
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.5, paddle: up}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
  - {at_s: 3.0, paddle: up}
  - {at_s: 5.0, paddle: up}
  - {at_s: 7.5, pedal_pct: 20, ramp_s: 0.3}
  - {at_s: 8.0, paddle: down}
checks:
  - name: 1st held in manual mode until the first pull
    always: gear == 1
    from_s: 1.5
    to_s: 3.0
  - name: up-paddle 1 gives 2nd
    eventually: gear == 2
    from_s: 3.0
    within_ms: 600
  - name: 2nd held until the next pull
    always: gear == 2
    from_s: 3.6
    to_s: 5.0
  - name: up-paddle 2 gives 3rd
    eventually: gear == 3
    from_s: 5.0
    within_ms: 600
  - name: 3rd held until the down-paddle
    always: gear == 3
    from_s: 5.6
    to_s: 8.0
  - name: down-paddle gives 2nd
    eventually: gear == 2
    from_s: 8.0
    within_ms: 900
  - name: 2nd held afterwards
    always: gear == 2
    from_s: 8.9
  - name: exactly three shifts
    metric: shift_count
    equals: 3
  - dtc: none
