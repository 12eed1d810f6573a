"""The configuration layer: every configuration file kind read by one schema mechanism.

:mod:`hil.config.schema` is the mechanism (declared keys, one error style ``FILE: line N:
path.to.key: problem``); one module per file kind declares its schema and reads a file into
frozen dataclasses (:mod:`hil.config.signal_map`); :mod:`hil.config.blocks` holds the blocks
several kinds share (E2E, CAN FD, cycle time, diagnostics addressing) and
:mod:`hil.config.map_file` the maps' ``extends:``.  The runtime packages receive the
dataclasses and check them against what only they know (the DBCs).
"""
