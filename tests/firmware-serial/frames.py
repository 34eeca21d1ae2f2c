#!/usr/bin/env python3
"""The serial link's framing written a second time, from docs/contracts/wire-format.md alone:
COBS, CRC-32C, the link report. tests/firmware/run.sh drives the serial image with it, and its
self-test checks it against the frames pinned in the contract."""

import struct
import sys

REPORT_TAG = 0xF1


def _crc_table():
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_TABLE = _crc_table()


def crc32c(data):
    """CRC-32C: reflected polynomial 0x82F63B78, initial and final value 0xFFFFFFFF."""
    c = 0xFFFFFFFF
    for b in data:
        c = _TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def cobs_encode(data):
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def cobs_decode(data):
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        if code == 0 or i + code > len(data) + (1 if code == 1 else 0):
            raise ValueError("not a COBS encoding")
        out += data[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def frame(payload):
    """One frame: COBS(payload, CRC-32C little-endian), then the delimiter 0x00."""
    return cobs_encode(payload + struct.pack("<I", crc32c(payload))) + b"\x00"


def open_frame(body):
    """The payload of a frame (the bytes between delimiters), or ValueError."""
    data = cobs_decode(body)
    if len(data) < 5:
        raise ValueError("frame too short")
    payload, crc = data[:-4], struct.unpack("<I", data[-4:])[0]
    if crc32c(payload) != crc:
        raise ValueError("CRC mismatch")
    return payload


def varint(n):
    out = bytearray()
    while True:
        out.append((n & 0x7F) | (0x80 if n > 0x7F else 0))
        n >>= 7
        if not n:
            return bytes(out)


def read_varint(data, i):
    n, shift = 0, 0
    while True:
        b = data[i]
        n |= (b & 0x7F) << shift
        i += 1
        if b < 0x80:
            return n, i
        shift += 7


def report_request(nonce):
    return frame(bytes([REPORT_TAG]) + varint(nonce))


def parse_report(payload):
    """(nonce, status, [frames, served, crc, encoding, too_long]) of a report payload."""
    if payload[0] != REPORT_TAG:
        raise ValueError("not a report")
    nonce, i = read_varint(payload, 1)
    status, i = payload[i], i + 1
    counters = []
    for _ in range(5):
        v, i = read_varint(payload, i)
        counters.append(v)
    if i != len(payload):
        raise ValueError("bytes after the report")
    return nonce, status, counters


def self_test():
    # The worked example's request (docs/contracts/wire-format.md) and its pinned frame.
    request = bytes.fromhex(
        "01ac0200000000000000000000803f0000003f04020001010000803e0000803e000000000000803e"
        "0000803d0000000000008040020000803e01")
    assert crc32c(b"123456789") == 0xE3069283, "CRC-32C check value"
    f = frame(request)
    assert open_frame(f[:-1]) == request
    assert cobs_decode(cobs_encode(bytes(600))) == bytes(600)
    assert cobs_decode(cobs_encode(bytes(range(1, 256)) * 3)) == bytes(range(1, 256)) * 3
    return f.hex()


def _frames(sock):
    """The frames the device sends (the bytes between delimiters), as they come."""
    buf = bytearray()
    while True:
        chunk = sock.recv(4096)
        if not chunk:
            raise EOFError("the device closed the link")
        buf += chunk
        while 0 in buf:
            i = buf.index(0)
            body, buf = bytes(buf[:i]), buf[i + 1:]
            if body:
                yield body


def drive(socket_path, vectors_dir):
    """Sends every committed request of vectors_dir to the serving image on socket_path, one
    frame at a time, and checks each reply against expected.txt; then asks for a report. Prints
    `SERVED n` and the report's counters; exits non-zero on any difference."""
    import socket
    import time
    with open(f"{vectors_dir}/requests.bin", "rb") as f:
        data = f.read()
    requests, i = [], 0
    while i < len(data):
        n = struct.unpack_from("<I", data, i)[0]
        requests.append(data[i + 4:i + 4 + n])
        i += 4 + n
    with open(f"{vectors_dir}/expected.txt") as f:
        expected = [bytes.fromhex(l.split()[2]) for l in f if l.startswith("VEC ")]
    sock = socket.socket(socket.AF_UNIX)
    deadline = time.time() + 20
    while True:
        try:
            sock.connect(socket_path)
            break
        except OSError:
            if time.time() > deadline:
                raise
            time.sleep(0.05)
    sock.settimeout(30)
    incoming = _frames(sock)
    bad = 0
    for k, (req, want) in enumerate(zip(requests, expected)):
        sock.sendall(b"\x00" + frame(req))
        while True:
            payload = open_frame(next(incoming))
            if payload[0] != REPORT_TAG:
                break
        if payload != want:
            print(f"vector {k}: reply {payload.hex()} is not expected.txt's {want.hex()}")
            bad += 1
    sock.sendall(b"\x00" + report_request(0x38))
    while True:
        payload = open_frame(next(incoming))
        if payload[0] == REPORT_TAG:
            nonce, status, counters = parse_report(payload)
            if nonce == 0x38 and status == 0:
                break
    print(f"SERVED {len(requests)} {' '.join(map(str, counters))}")
    return bad == 0 and len(requests) == len(expected)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--drive"]:
        sys.exit(0 if drive(sys.argv[2], sys.argv[3]) else 1)
    if sys.argv[1:] == ["--self-test"]:
        print(self_test())
    elif sys.argv[1:2] == ["--frame"]:
        print(frame(bytes.fromhex(sys.argv[2])).hex())
