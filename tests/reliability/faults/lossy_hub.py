#!/usr/bin/env python3
"""A learning Ethernet switch in user space that loses and delays frames.

Stands in for `tc qdisc ... netem` on kernels built without sch_netem
(test_netem.sh uses netem when the kernel has it). Run it in the switch
namespace on the switch ends of the hosts' veth pairs (no kernel bridge):

    lossy_hub.py --loss 0.1 --delay-ms 5 [--jitter-ms J] [--seed S] --stats FILE pw pa pb

Every IPv4 frame (fragments included) that crosses the switch is dropped
with probability --loss and otherwise delivered --delay-ms (+- uniform
--jitter-ms, which reorders frames) after it arrived, i.e. each packet from
one host to another is impaired once, as with netem on the sender's veth.
ARP and other non-IPv4 frames pass without loss or delay (address
resolution is not what the test is about, and a lost ARP reply stalls a
link for a second). Forwarding learns source MAC addresses; unknown and
broadcast destinations are flooded. UDP checksums are cleared (see
without_udp_checksum). On SIGTERM/SIGINT it writes
"frames=N dropped=D delayed=F reordered=R" to --stats and exits 0.
"""
import argparse
import heapq
import random
import select
import signal
import socket
import sys
import time

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4  # our own transmissions, seen again by the packet socket
ETHERTYPE_IPV4 = 0x0800


def without_udp_checksum(frame):
    """The frame with the UDP checksum of an IPv4 datagram set to 0 ("none").

    The hosts' veths offload checksums: a captured UDP packet carries only
    the pseudo-header sum, which the receiver would reject once the packet
    has been sent again from user space (there is no ethtool here to turn
    the offload off). Zero is a valid IPv4 UDP checksum meaning "not
    computed"; the IP header checksum is always computed in software.
    """
    ihl = (frame[14] & 0x0F) * 4
    first_fragment = int.from_bytes(frame[20:22], "big") & 0x1FFF == 0
    if frame[23] != 17 or not first_fragment or len(frame) < 14 + ihl + 8:
        return frame
    out = bytearray(frame)
    out[14 + ihl + 6 : 14 + ihl + 8] = b"\0\0"
    return bytes(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ports", nargs="+", help="interfaces of the switch (the hosts' veth peers)")
    ap.add_argument("--loss", type=float, default=0.1, help="drop probability of an IPv4 frame (0..1)")
    ap.add_argument("--delay-ms", type=float, default=5.0, help="delay of a delivered IPv4 frame [ms]")
    ap.add_argument("--jitter-ms", type=float, default=0.0, help="uniform +- jitter of the delay [ms]")
    ap.add_argument("--seed", type=int, default=1, help="seed of the loss and jitter draws")
    ap.add_argument("--stats", help="file to write the counters to on exit")
    args = ap.parse_args()
    if not 0 <= args.loss < 1 or args.delay_ms < 0 or not 0 <= args.jitter_ms <= args.delay_ms:
        ap.error("need 0 <= loss < 1, delay >= 0 and 0 <= jitter <= delay")
    rng = random.Random(args.seed)
    socks = {}
    for name in args.ports:
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        s.bind((name, 0))
        s.setblocking(False)
        socks[name] = s
    by_fd = {s.fileno(): name for name, s in socks.items()}
    where = {}  # MAC -> port
    queue = []  # (due, sequence, port, frame)
    counters = {"frames": 0, "dropped": 0, "delayed": 0, "reordered": 0}
    newest_sent = {name: 0 for name in socks}  # per port: the latest arrival sent so far
    seq = 0
    running = True

    def stop(*_):
        nonlocal running
        running = False

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    while running:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, arrival, port, frame = heapq.heappop(queue)
            if arrival < newest_sent[port]:
                counters["reordered"] += 1  # overtaken by a frame that arrived after it
            newest_sent[port] = max(newest_sent[port], arrival)
            try:
                socks[port].send(frame)
            except OSError:
                pass  # a port going down at the end of a test
        timeout = max(0.0, queue[0][0] - now) if queue else 0.2
        try:
            ready, _, _ = select.select(list(socks.values()), [], [], timeout)
        except InterruptedError:
            continue
        for s in ready:
            src_port = by_fd[s.fileno()]
            while True:
                try:
                    frame, addr = s.recvfrom(65535)
                except (BlockingIOError, InterruptedError):
                    break
                if addr[2] == PACKET_OUTGOING or len(frame) < 14:
                    continue
                counters["frames"] += 1
                dst, src = frame[0:6], frame[6:12]
                where[src] = src_port
                out = [where[dst]] if dst in where else [p for p in socks if p != src_port]
                out = [p for p in out if p != src_port]
                if int.from_bytes(frame[12:14], "big") != ETHERTYPE_IPV4:
                    for p in out:
                        try:
                            socks[p].send(frame)
                        except OSError:
                            pass
                    continue
                frame = without_udp_checksum(frame)
                if rng.random() < args.loss:
                    counters["dropped"] += 1
                    continue
                counters["delayed"] += 1
                due = time.monotonic() + (args.delay_ms + rng.uniform(-args.jitter_ms, args.jitter_ms)) / 1000
                for p in out:
                    seq += 1
                    heapq.heappush(queue, (due, seq, p, frame))
    if args.stats:
        with open(args.stats, "w") as f:
            f.write(" ".join(f"{k}={v}" for k, v in counters.items()) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
