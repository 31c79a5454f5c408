"""Classify the frames of a V2V radio link: V2V samples, DDS discovery, other traffic.

Shared by the experiment's radio channel (scripts/pfs_experiment/channel.py), which classifies
each frame once as it crosses the channel. The rules are those of tests/network/v2v_link_test.sh's
analyser: an RTPS datagram with a DATA submessage from a user writer is a sample; one whose
submessages only concern builtin endpoints (SPDP, SEDP, the liveliness writer) is discovery;
everything else (ARP, IGMP, non-RTPS UDP, RTPS of user endpoints without data) is other.
"""
import struct

SPDP_WRITER = 0x000100C2
SEDP_PUB_WRITER = 0x000003C2
SEDP_SUB_WRITER = 0x000004C2
PID_TOPIC_NAME = 0x0005
PID_ENDPOINT_GUID = 0x005A
PID_PARTICIPANT_GUID = 0x0050
PID_SENTINEL = 0x0001


def v2v_sample_ids(cdr):
    """(vehicle_id, stamp_ns) of a serialized pfs_msgs/msg/PfsMapV2V (CDR, encapsulation first),
    or (vehicle_id, None) when the codec payload is not one this parser knows (formats 0xB4 and
    0xB5, docs/v2v-format.md: format byte, then S(vehicle id) = 6-bit length L and L bits, then
    the 64-bit stamp, most significant bit first)."""
    if len(cdr) < 12:
        return None, None
    le = cdr[1] & 1
    vid, n = struct.unpack('<II' if le else '>II', cdr[4:12])
    payload = cdr[12:12 + n]
    if len(payload) < 12 or payload[0] not in (0xB4, 0xB5):
        return vid, None
    bits = int.from_bytes(payload[1:13], 'big')  # 96 bits: enough for 6 + 32 + 64
    total = 96
    L = bits >> (total - 6)
    if L > 32:
        return vid, None
    off = 6 + L
    stamp = (bits >> (total - off - 64)) & ((1 << 64) - 1)
    if stamp >= 1 << 63:
        stamp -= 1 << 64
    return vid, stamp


def _params(pl):
    """Parameters of a PL_CDR serialized payload: (pid, bytes) pairs."""
    if len(pl) < 4:
        return
    le = pl[1] & 1
    p = 4
    fmt = '<HH' if le else '>HH'
    while p + 4 <= len(pl):
        pid, ln = struct.unpack(fmt, pl[p:p + 4])
        if pid == PID_SENTINEL:
            return
        yield pid & 0x3FFF, pl[p + 4:p + 4 + ln], le
        p += 4 + ln


def _skip_inline_qos(body, le):
    """The serialized payload of a DATA submessage body whose inline QoS (flag Q) comes first:
    a parameter list without encapsulation, up to its sentinel."""
    p = 0
    fmt = '<HH' if le else '>HH'
    while p + 4 <= len(body):
        pid, ln = struct.unpack(fmt, body[p:p + 4])
        p += 4 + ln
        if pid == PID_SENTINEL:
            return body[p:]
    return b''


def classify(frame):
    """One Ethernet frame -> (kind, info): kind 'sample', 'discovery' or 'other'; info a dict
    with 'prefix' (RTPS guid prefix of the sender, hex), for samples 'vid' and 'stamp', for SEDP
    announcements of V2V endpoints 'sedp' ('pub' or 'sub') and 'endpoint_prefix'."""
    info = {}
    if len(frame) < 42 or frame[12:14] != b'\x08\x00':
        return 'other', info
    ip = frame[14:]
    if ip[9] != 17:
        return 'other', info
    ihl = (ip[0] & 15) * 4
    ip_len = struct.unpack('>H', ip[2:4])[0]
    data = ip[ihl + 8:ip_len]
    if data[:4] != b'RTPS' or len(data) < 20:
        return 'other', info
    info['prefix'] = data[8:20].hex()
    p = 20
    sample = builtin = False
    while p + 4 <= len(data):
        sid, fl = data[p], data[p + 1]
        le = fl & 1
        ln = struct.unpack('<H' if le else '>H', data[p + 2:p + 4])[0]
        body = data[p + 4:p + 4 + ln] if ln else data[p + 4:]
        if sid in (0x15, 0x16) and len(body) >= 16:  # DATA, DATA_FRAG
            wid = struct.unpack('>I', body[8:12])[0]
            if (wid & 0xC0) == 0xC0:
                builtin = True
                if sid == 0x15 and wid in (SEDP_PUB_WRITER, SEDP_SUB_WRITER) and fl & 0x04:
                    otiq = struct.unpack('<H' if le else '>H', body[2:4])[0]
                    pl = body[4 + otiq:]
                    if fl & 0x02:  # inline QoS first: skip it
                        pl = _skip_inline_qos(pl, le)
                    topic, ep = None, None
                    for pid, val, ple in _params(pl):
                        if pid == PID_TOPIC_NAME and len(val) >= 4:
                            n = struct.unpack('<I' if ple else '>I', val[:4])[0]
                            topic = val[4:4 + n].rstrip(b'\0').decode('ascii', 'replace')
                        elif pid == PID_ENDPOINT_GUID and len(val) >= 16:
                            ep = val[:12].hex()
                    if topic and topic.endswith('pfs/v2v') and ep:
                        info['sedp'] = 'pub' if wid == SEDP_PUB_WRITER else 'sub'
                        info['endpoint_prefix'] = ep
            else:
                sample = True
                if sid == 0x15 and fl & 0x04:
                    otiq = struct.unpack('<H' if le else '>H', body[2:4])[0]
                    pl = body[4 + otiq:]
                    if fl & 0x02:
                        pl = _skip_inline_qos(pl, le)
                    vid, stamp = v2v_sample_ids(pl)
                    info['vid'], info['stamp'] = vid, stamp
        elif sid in (0x06, 0x07, 0x08, 0x12, 0x13) and len(body) >= 8:  # ACKNACK HB GAP NACK_FRAG HB_FRAG
            rid, wid = struct.unpack('>II', body[0:8])
            if (wid & 0xC0) == 0xC0 or (rid & 0xC0) == 0xC0:
                builtin = True
        if ln == 0 and sid not in (0x01, 0x09):
            break
        p += 4 + ln
    if sample:
        return 'sample', info
    if builtin:
        return 'discovery', info
    return 'other', info
