"""A second example customer TCU (examples/second_tcu/tcu.py)."""
