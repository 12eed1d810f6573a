"""The controller's collaborators alone: the driver's commands, the gear choice under limp home,
the clutches, the engine guard and the status (whole runs hold them together: test_shifts,
test_faults and the run folders of the shipped scenarios)."""

from __future__ import annotations

import pytest

from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch import ClutchModel
from hil.tcu.clutch_control import OPEN_BEFORE_MOVING_S, ClutchControl
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.driver import LEVER_D, LEVER_M, LEVER_N, LEVER_P, LEVER_R, LEVER_S, DriverCommands
from hil.tcu.engine_guard import OpenEngineGuard
from hil.tcu.gear_choice import GearChoice
from hil.tcu.rails import ShaftRails
from hil.tcu.schedule import ShiftSchedule
from hil.tcu.status import Mode, tcu_state, write_status
from hil.tcu.values import TcuInputs, TcuOutputs, TcuState
from hil.tcu.vehicle_state import VehicleState

S = 1_000_000_000


def _lever(inp: TcuInputs, lever: int, up: bool = False, down: bool = False) -> TcuInputs:
    inp.selector_valid = True
    inp.selector_lever = float(lever)
    inp.paddle_up = 1.0 if up else 0.0
    inp.paddle_down = 1.0 if down else 0.0
    return inp


def test_a_paddle_pull_counts_once_and_starts_manual_mode(cal: TcuCalibration) -> None:
    driver, inp = DriverCommands(cal), TcuInputs()
    driver.read(_lever(inp, LEVER_D, up=True), 0)
    assert driver.edge_up and driver.manual and driver.selector == LEVER_M
    driver.read(_lever(inp, LEVER_D, up=True), 10_000_000)  # still held: no second pull
    assert not driver.edge_up and driver.manual
    driver.read(_lever(inp, LEVER_D), 20_000_000)
    driver.read(_lever(inp, LEVER_D, down=True), 30_000_000)
    assert driver.edge_down


def test_manual_mode_ends_after_the_timeout_in_d_not_in_s(cal: TcuCalibration) -> None:
    timeout_ns = int(cal.schedule.manual_timeout_s * S)
    for lever, stays in ((LEVER_D, False), (LEVER_S, True)):
        driver, inp = DriverCommands(cal), TcuInputs()
        driver.read(_lever(inp, lever, up=True), 0)
        driver.manual_gear = 3
        driver.read(_lever(inp, lever), timeout_ns)
        assert driver.manual  # not yet: the timeout is strictly exceeded
        driver.read(_lever(inp, lever), timeout_ns + 1)
        assert driver.manual is stays
        assert driver.manual_gear == (3 if stays else 0)


def test_moving_the_lever_ends_manual_mode_and_an_invalid_selector_pulls_nothing(
    cal: TcuCalibration,
) -> None:
    driver, inp = DriverCommands(cal), TcuInputs()
    driver.read(_lever(inp, LEVER_S, up=True), 0)
    driver.read(_lever(inp, LEVER_D), 10_000_000)
    assert not driver.manual and driver.selector == LEVER_D
    driver.read(_lever(inp, LEVER_D, up=True), 20_000_000)
    inp.selector_valid = False
    driver.read(inp, 30_000_000)
    assert not driver.edge_up and driver.lever == LEVER_D
    driver.read(_lever(inp, 9), 40_000_000)  # not a lever position: neutral
    assert driver.lever == LEVER_N


def test_a_change_of_direction_waits_for_low_speed(cal: TcuCalibration) -> None:
    driver, inp = DriverCommands(cal), TcuInputs()
    limit = cal.schedule.reverse_max_kmh
    driver.read(_lever(inp, LEVER_R), 0)
    assert driver.request(limit + 1.0) == "N" and driver.request(limit) == "R"
    driver.read(_lever(inp, LEVER_D), 10_000_000)
    assert driver.request(-(limit + 1.0)) == "N" and driver.request(-limit) == "D"
    driver.read(_lever(inp, LEVER_P), 20_000_000)
    assert driver.request(0.0) == "N"


class _Parts:
    """The collaborators as the controller wires them, without the controller."""

    def __init__(self, cal: TcuCalibration) -> None:
        self.diagnostics = Diagnostics(cal)
        self.rails = {1: ShaftRails(1, cal), 2: ShaftRails(2, cal)}
        self.state = VehicleState(cal, self.diagnostics, self.rails)
        self.driver = DriverCommands(cal)
        self.choice = GearChoice(
            cal, ShiftSchedule(cal), self.diagnostics, self.rails, self.state, self.driver
        )
        self.clutches = ClutchControl(ClutchModel(cal), self.rails)

    def at_speed(self, kmh: float) -> None:
        self.state.out_rpm = kmh / self.state.kmh_per_rpm
        self.state.speed = kmh


def test_limp_home_takes_the_nearest_allowed_gear(cal: TcuCalibration) -> None:
    parts = _Parts(cal)
    parts.at_speed(60.0)
    choice = parts.choice
    assert choice.best_forward(3) == 3
    parts.rails[1].failed_gears.add(3)  # 3rd's synchroniser gave up
    assert not choice.allowed(3) and choice.allowed(0)
    assert choice.best_forward(3) in (2, 4)
    parts.diagnostics.shaft_ok[2] = False  # the even shaft is suspect too
    assert choice.best_forward(3) in (1, 5)
    assert choice.drive_target(3) == choice.best_forward(3)


def test_a_held_gear_and_reverse_stay(cal: TcuCalibration) -> None:
    parts = _Parts(cal)
    parts.at_speed(120.0)
    parts.state.pedal = 100.0
    assert parts.choice.drive_target(1) != 1  # 1st at 120 km/h: the schedule shifts
    parts.diagnostics.hold_gear = True
    assert parts.choice.drive_target(1) == 1
    parts.diagnostics.hold_gear = False
    assert parts.choice.drive_target(-1) == -1


def test_standing_the_launch_gear_is_first_or_reverse(cal: TcuCalibration) -> None:
    parts = _Parts(cal)
    parts.at_speed(0.0)
    assert parts.choice.launch_gear(reverse=False) == 1
    assert parts.choice.launch_gear(reverse=True) == -1
    assert parts.choice.neighbour(-1, 2) == 2  # standing: 2nd ready beside reverse
    parts.diagnostics.shaft_ok[1] = False  # reverse and the odd gears' shaft is suspect
    assert parts.choice.launch_gear(reverse=True) == 0
    assert parts.choice.launch_gear(reverse=False) == 2


def test_forks_move_only_once_their_clutch_has_been_open_and_empty(cal: TcuCalibration) -> None:
    parts = _Parts(cal)
    clutches = parts.clutches
    positions = [0.0, 0.0, 0.0, 0.0]
    clutches.carry(1, 50.0)
    assert clutches.torque == [0.0, 50.0, 0.0] and clutches.prefill == [False, True, False]
    assert clutches.command(1, 0.01, safe=False) > 0.0 and clutches.open_s[1] == 0.0
    clutches.preselect(1, 3, positions, 0, hold=False)
    assert parts.rails[1].targets == [0.0, 0.0]  # carrying: shaft 1's forks stay
    clutches.open_both()
    assert clutches.command(1, 0.01, safe=False) == 0.0
    assert not clutches.open_on(1)
    clutches.command(1, OPEN_BEFORE_MOVING_S, safe=False)
    assert clutches.open_on(1)
    clutches.preselect(1, 3, positions, 0, hold=True)
    assert parts.rails[1].targets == [0.0, 0.0]  # held (safe state, gear held): no move
    clutches.preselect(1, 3, positions, 0, hold=False)
    assert parts.rails[1].targets != [0.0, 0.0]


def test_the_engine_guard_limits_a_free_revving_engine(cal: TcuCalibration) -> None:
    parts = _Parts(cal)
    guard, out, inp = OpenEngineGuard(cal), TcuOutputs(), TcuInputs()
    inp.engine_valid = inp.shaft_speeds_valid = True
    state = parts.state
    state.n_e, state.td = cal.engine.open_limit_rpm + 500.0, 200.0
    guard.apply(out, inp, state, parts.clutches, slipping=True)  # a launch slips on purpose
    assert out.engine_intervention == 0
    guard.apply(out, inp, state, parts.clutches, slipping=False)
    expected = 200.0 - cal.engine.open_limit_gain_nm_per_rpm * 500.0
    assert out.engine_intervention == 1
    assert out.engine_torque_request_nm == pytest.approx(max(expected, 0.0))
    out = TcuOutputs()
    parts.clutches.carry(1, 100.0)
    inp.shaft1_speed_rpm = state.n_e  # closed and turning with the engine: the drive holds
    guard.apply(out, inp, state, parts.clutches, slipping=False)
    assert out.engine_intervention == 0


def test_the_status_says_safe_limp_degraded_or_normal(cal: TcuCalibration) -> None:
    diag = Diagnostics(cal)
    assert tcu_state(Mode.INIT, diag) == TcuState.INIT
    assert tcu_state(Mode.DRIVE, diag) == TcuState.NORMAL
    assert tcu_state(Mode.SAFE, diag) == TcuState.SAFE_STATE
    diag.degraded = True
    assert tcu_state(Mode.DRIVE, diag) == TcuState.DEGRADED
    diag.limp = True
    assert tcu_state(Mode.DRIVE, diag) == TcuState.LIMP_HOME
    diag.safe_state = True
    assert tcu_state(Mode.INIT, diag) == TcuState.SAFE_STATE
    out, driver = TcuOutputs(), DriverCommands(cal)
    driver.read(_lever(TcuInputs(), LEVER_D), 0)
    write_status(out, Mode.SHIFT, Diagnostics(cal), driver, gear=2, target_gear=3)
    assert (out.gear_actual, out.gear_target, out.display_gear, out.shift_active) == (2, 3, 3, 1)
    write_status(out, Mode.NEUTRAL, Diagnostics(cal), driver, gear=2, target_gear=0)
    assert (out.gear_actual, out.display_gear, out.limp_home) == (0, 0, 0)
