# Session handling and negative responses, as a tester sees them: the calibration DID is
# writable only in the extended session, the extended session survives on tester present and
# ends after S3 without it, and every refusal carries the right NRC.
scenario: session_and_nrc
description: >
  Writes, reads, unknown services and DIDs, wrong lengths, an unsupported session and a reset
  while driving, each checked for its positive or negative response (NRC 0x11, 0x12, 0x13,
  0x22, 0x31, 0x7F) and the slow ones (0x2E, 0x14) for P2 and P2* around their 0x78.
duration_s: 16
timeline:
  - {at_s: 0.5, uds: write_did, did: calibration, value: 35, label: write in default session}
  - {at_s: 1.0, uds: session, session: extended, label: extended session}
  - {at_s: 1.1, uds: tester_present, enabled: true}
  - {at_s: 1.5, uds: write_did, did: calibration, value: 35, label: write creep torque}
  - {at_s: 1.6, uds: write_did, did: calibration, value: out_of_range, label: write out of range}
  - {at_s: 2.0, uds: raw, hex: "31 01 02 03", label: routine control}
  - {at_s: 2.2, uds: read_did, did: 0xABCD, label: unknown DID}
  - {at_s: 2.4, uds: raw, hex: "19 03", label: unsupported sub-function}
  - {at_s: 2.6, uds: raw, hex: "22 01", label: bad length}
  - {at_s: 2.8, uds: session, session: programming, label: programming session}
  - {at_s: 3.0, selector: D}
  - {at_s: 3.5, pedal_pct: 30}
  - {at_s: 6.0, uds: reset, label: reset while driving}
  - {at_s: 7.0, uds: write_did, did: calibration, value: 30, label: write on tester present}
  - {at_s: 7.5, uds: tester_present, enabled: false}
  - {at_s: 8.0, uds: clear, label: clear}
  - {at_s: 8.5, uds: read_dtcs, functional: true, label: functional read}
  - {at_s: 14.5, uds: write_did, did: calibration, value: 30, label: write after S3}
checks:
  - {name: default session refuses the write, uds_response: write in default session, nrc: serviceNotSupportedInActiveSession}
  - {name: extended session granted, uds_response: extended session, positive: true}
  - {name: extended session answers within P2, uds_response: extended session, timing: p2}
  - {name: write accepted in the extended session, uds_response: write creep torque, positive: true}
  - {name: write answers within P2 and P2*, uds_response: write creep torque, timing: p2}
  - name: the written creep torque reads back
    uds_did: calibration
    equals: 35
    from_s: 1.9
    to_s: 2.0
  - {name: value out of range, uds_response: write out of range, nrc: requestOutOfRange}
  - {name: unknown service, uds_response: routine control, nrc: serviceNotSupported}
  - {name: unknown DID, uds_response: unknown DID, nrc: 0x31}
  - {name: unsupported sub-function, uds_response: unsupported sub-function, nrc: subFunctionNotSupported}
  - {name: wrong length, uds_response: bad length, nrc: incorrectMessageLengthOrInvalidFormat}
  - {name: programming session refused, uds_response: programming session, nrc: 0x12}
  - {name: no reset while driving, uds_response: reset while driving, nrc: conditionsNotCorrect}
  - {name: tester present keeps the session, uds_response: write on tester present, positive: true}
  - {name: clear within P2 and P2*, uds_response: clear, timing: p2}
  - {name: functional request answered, uds_response: functional read, positive: true}
  - {name: the session ended after S3, uds_response: write after S3, nrc: 0x7F}
  - {name: still driving, metric: final_speed_kmh, at_least: 20}
