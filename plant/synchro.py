"""Shift-fork kinematics: free travel, synchroniser blocking, dog engagement, interlock.

Pure functions on plain floats so the rules can be tested alone; :class:`plant.model.Plant`
decides *whether* the blocker holds (speed difference, sync fault) and whether the dogs are too
loaded to come out, and this module moves the fork accordingly.

Travel (mm, sign = side): 0 .. sync point is free travel; at the sync point the blocker ring
holds the fork while the cone synchronises the shaft to the gear; from the sync point to the
engaged travel the dogs slide in (the cone keeps pulling the last rpm out); beyond
``engaged_mm`` the gear transmits torque.  Moving back, the gear is released below
``engaged_mm`` — unless the dogs carry torque, which holds the fork at ``engaged_mm``.
"""

from __future__ import annotations

__all__ = ["advance_fork", "cone_pressing"]


def advance_fork(
    pos: float,
    target: float,
    max_step: float,
    *,
    sync_mm: float,
    engaged_mm: float,
    end_mm: float,
    limit_mm: float,
    blocked: bool,
    held_in: bool,
) -> float:
    """Fork position after one step of a servo of speed ``max_step`` per step toward ``target``.

    ``limit_mm`` is the interlock limit (the neutral band while another rail on the shaft is out
    of neutral); ``blocked`` says the synchroniser on the target's side blocks at the sync point;
    ``held_in`` says the gear at ``pos`` is loaded and cannot be pulled out.
    """
    delta = target - pos
    reach = max_step * 1.000001  # arrive exactly, whatever the rounding of earlier steps
    if delta > reach:
        new = pos + max_step
    elif delta < -reach:
        new = pos - max_step
    else:
        new = target
    if new > end_mm:
        new = end_mm
    elif new < -end_mm:
        new = -end_mm
    abs_new = abs(new)
    abs_pos = abs(pos)
    if abs_new > limit_mm and abs_new > abs_pos:
        bound = limit_mm if limit_mm > abs_pos else abs_pos
        new = bound if new > 0.0 else -bound
        abs_new = bound
    if blocked and abs_new > sync_mm and abs_pos <= sync_mm and (new > 0.0) == (target > 0.0):
        new = sync_mm if new > 0.0 else -sync_mm
    if held_in and abs_pos >= engaged_mm and abs(new) < engaged_mm:
        new = engaged_mm if pos > 0.0 else -engaged_mm
    return new


def cone_pressing(pos: float, target: float, sync_mm: float, engaged_mm: float) -> bool:
    """True while the fork pushes the sleeve against the cone of the gear on the target's side."""
    if target > 0.0:
        return sync_mm <= pos < engaged_mm and target > sync_mm
    if target < 0.0:
        return -engaged_mm < pos <= -sync_mm and target < -sync_mm
    return False
