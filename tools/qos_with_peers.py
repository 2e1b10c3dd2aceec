#!/usr/bin/python3
"""Writes a copy of mimic's QoS profiles whose UDP participant (mimic.udp) discovers by unicast to
the given initial peers, for hosts without multicast between them.

    qos_with_peers.py SRC.xml DST.xml HOST[:PORT] [HOST[:PORT] ...]

A HOST is an IPv4 address; PORT, when given, is the peer's metatraffic unicast port (by default Fast
DDS tries the ports of the first participants on that host in the domain). DST is written whole or
not at all.
"""
import ipaddress
import os
import sys
import tempfile


def main(argv):
    if len(argv) < 4:
        sys.stderr.write(__doc__)
        return 2
    src, dst, peers = argv[1], argv[2], argv[3:]
    locators = []
    for peer in peers:
        host, _, port = peer.partition(":")
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            sys.stderr.write(f"qos_with_peers: '{peer}': expected an IPv4 address, optionally :PORT\n")
            return 2
        if port and not (port.isdigit() and 0 < int(port) < 65536):
            sys.stderr.write(f"qos_with_peers: '{peer}': the port must be 1-65535\n")
            return 2
        port_xml = f"<port>{port}</port>" if port else ""
        locators.append(f"<locator><udpv4><address>{host}</address>{port_xml}</udpv4></locator>")
    try:
        text = open(src).read()
    except OSError as e:
        sys.stderr.write(f"qos_with_peers: {src}: {e.strerror}\n")
        return 1
    start = text.find('<participant profile_name="mimic.udp">')
    builtin = text.find("<builtin>", start)
    if start < 0 or builtin < 0:
        sys.stderr.write(f"qos_with_peers: {src}: no <builtin> in participant profile mimic.udp\n")
        return 1
    at = builtin + len("<builtin>")
    text = text[:at] + "\n          <initialPeersList>" + "".join(locators) + "</initialPeersList>" + text[at:]
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(dst)) or ".", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, dst)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
