"""Software-in-the-loop: external TCU firmware in lock-step with the bench's virtual time.

``client`` is the protocol codec and a TCU-side client (standard library only; see
docs/lockstep-protocol.md), ``server`` the bench's end (a node on the bench clock), ``adapters``
python-can buses and a clock backed by a client, so a python-can TCU (the reference one) runs
in lock-step unchanged.  Nothing is imported here, so ``hil.sil.client`` loads on its own.
"""

__all__: list[str] = []
