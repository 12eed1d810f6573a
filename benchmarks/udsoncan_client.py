"""A tester written with udsoncan's Client alone (can-isotp's CanStack on a python-can bus):
run as a script against ``hil tcu`` (benchmarks/bench_cross_process.py); prints what it read
as one JSON line.

Nothing of dct-hil is imported except the DID layouts (to tell udsoncan how to decode them,
as a tester is told by the ECU's diagnostic description).
"""

from __future__ import annotations

import json
import sys

import can
import isotp
import udsoncan
from udsoncan.client import Client
from udsoncan.connections import PythonIsoTpConnection
from udsoncan.exceptions import NegativeResponseException
from udsoncan.services import ReadDTCInformation

from hil.uds.description import did_config


def main(channel: str, port: int) -> int:
    bus = can.Bus(interface="udp_multicast", channel=channel, port=port, ignore_config=True)
    stack = isotp.CanStack(
        bus,
        address=isotp.Address(isotp.AddressingMode.Normal_11bits, txid=0x7E1, rxid=0x7E9),
        params={"tx_padding": 0xCC, "tx_data_min_length": 8, "blocking_send": False},
    )
    config = dict(udsoncan.configs.default_client_config)
    config["data_identifiers"] = did_config()
    config["request_timeout"] = 5.0
    config["p2_timeout"] = 2.0
    config["p2_star_timeout"] = 6.0
    # keep the client's own P2 after a session change: the server's 50 ms is a wall-clock wait
    # here, which a stall of this shared machine exceeds
    config["use_server_timing"] = False
    config["extended_data_size"] = 1
    out: dict[str, object] = {}
    try:
        with Client(PythonIsoTpConnection(stack), config=config) as client:
            mask = 0x08
            dtcs = client.get_dtc_by_status_mask(mask).service_data.dtcs
            out["confirmed"] = {f"0x{d.id:06X}": d.status.get_byte_as_int() for d in dtcs}
            count = client.get_number_of_dtc_by_status_mask(mask).service_data.dtc_count
            out["count"] = count
            values = client.read_data_by_identifier([0xF195, 0x0102, 0x0105]).service_data.values
            out["software_version"] = values[0xF195]
            out["gear"] = values[0x0102]
            out["dtc_count_did"] = values[0x0105]["dtc_count"]
            if dtcs:
                snap = client.get_dtc_snapshot_by_dtc_number(dtcs[0].id, record_number=0xFF)
                first = snap.service_data.dtcs[0]
                out["snapshot_dids"] = sorted(s.did for s in first.snapshots)
                ext = client.get_dtc_extended_data_by_dtc_number(dtcs[0].id, 0x01)
                out["occurrence"] = ext.service_data.dtcs[0].extended_data[0].raw_data[0]
            session = client.change_session(0x03).service_data
            out["p2"] = session.p2_server_max
            out["p2_star"] = session.p2_star_server_max
            client.write_data_by_identifier(0x0110, 42)
            out["creep_torque"] = client.read_data_by_identifier(0x0110).service_data.values[
                0x0110
            ]["creep_torque"]
            client.tester_present()
            try:
                client.change_session(0x02)
            except NegativeResponseException as exc:
                out["programming_nrc"] = exc.response.code
            client.clear_dtc(0xFFFFFF)
            after = client.get_dtc_by_status_mask(0x2F).service_data.dtcs
            out["after_clear"] = len(after)
            supported = client.read_dtc_information(
                ReadDTCInformation.Subfunction.reportSupportedDTCs
            )
            out["supported"] = len(supported.service_data.dtcs)
            client.change_session(0x01)
    finally:
        bus.shutdown()
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2])))
