"""FMI co-simulation through FMPy: FMUs as nodes on the bench's buses, the TCU or the plant.

``lsbus`` is the FMI-LS-BUS CAN operation codec (pure: bytes in, operations out), ``archive``
opens and checks an FMU (model description through FMPy, LS-BUS terminals, the binary for this
platform), ``node`` is the bench's bus simulation for an LS-BUS Network FMU (a
:class:`hil.bench.Node` on the bench clock).  Nothing is imported here, so ``hil.fmi.lsbus``
loads without FMPy.  docs/fmi.md is the specification of what the bench does.
"""

__all__: list[str] = []
