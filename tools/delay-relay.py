#!/usr/bin/env python3
"""A TCP relay that delays what it forwards (issue 12 item 4): this kernel has no netem, so RTT,
jitter and stalls are made here, in user space, between a client and guffd.

  tools/delay-relay.py --listen 127.0.0.1:7800 --upstream 127.0.0.1:7777 \\
      [--delay-ms 50] [--jitter-ms 10] [--stall-every S --stall-ms T] [--seed N]

Each direction of each connection is delayed on its own: a chunk read at time t is written at
max(t + delay + U(-jitter, +jitter), the previous chunk's time), so bytes keep their order (TCP's)
and the one-way delay is delay +- jitter; a round trip is twice that. --stall-every S --stall-ms T
holds every direction for T ms every S seconds (a Wi-Fi hiccup, a congested hop). Prints
"listening on HOST:PORT" once ready; stops on SIGTERM / SIGINT.
"""
import argparse
import asyncio
import random
import signal
import sys
import time


def parse_address(text):
    host, _, port = text.rpartition(':')
    if not host or not port.isdigit():
        raise argparse.ArgumentTypeError(f"{text}: expected HOST:PORT")
    return host, int(port)


class Stalls:
    """Every `every` seconds (from the start), the next `ms` milliseconds are a stall."""

    def __init__(self, every, ms):
        self.every, self.ms, self.start = every, ms, time.monotonic()

    def release_time(self, t):
        if self.every <= 0 or self.ms <= 0:
            return t
        phase = (t - self.start) % self.every
        stall = self.ms / 1000.0
        return t + (stall - phase) if phase < stall else t


async def pipe(reader, writer, delay, jitter, stalls, rng):
    queue = asyncio.Queue()
    last = 0.0

    async def deliver():
        while True:
            when, data = await queue.get()
            if data is None:
                break
            wait = when - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
            writer.write(data)
            await writer.drain()
        writer.close()

    sender = asyncio.ensure_future(deliver())
    try:
        while True:
            data = await reader.read(65536)
            if not data:
                break
            now = time.monotonic()
            when = max(now + delay + rng.uniform(-jitter, jitter), last)
            when = stalls.release_time(when)
            last = when
            await queue.put((when, data))
    except (ConnectionError, OSError):
        pass
    await queue.put((0.0, None))
    try:
        await sender
    except (ConnectionError, OSError):
        pass


async def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--listen', type=parse_address, required=True)
    ap.add_argument('--upstream', type=parse_address, required=True)
    ap.add_argument('--delay-ms', type=float, default=50.0, help='one-way delay (default 50)')
    ap.add_argument('--jitter-ms', type=float, default=0.0, help='uniform +- jitter on it (default 0)')
    ap.add_argument('--stall-every', type=float, default=0.0, help='seconds between stalls (0: none)')
    ap.add_argument('--stall-ms', type=float, default=0.0, help='each stall\'s length')
    ap.add_argument('--seed', type=int, default=1)
    a = ap.parse_args()
    if a.delay_ms < 0 or a.jitter_ms < 0 or a.jitter_ms > a.delay_ms:
        ap.error('need 0 <= jitter-ms <= delay-ms')
    rng = random.Random(a.seed)
    stalls = Stalls(a.stall_every, a.stall_ms)
    delay, jitter = a.delay_ms / 1000.0, a.jitter_ms / 1000.0

    async def on_client(client_reader, client_writer):
        try:
            up_reader, up_writer = await asyncio.open_connection(*a.upstream)
        except OSError as e:
            print(f"delay-relay: upstream {a.upstream}: {e}", file=sys.stderr)
            client_writer.close()
            return
        await asyncio.gather(pipe(client_reader, up_writer, delay, jitter, stalls, rng),
                             pipe(up_reader, client_writer, delay, jitter, stalls, rng))

    server = await asyncio.start_server(on_client, *a.listen)
    print(f"listening on {a.listen[0]}:{a.listen[1]}", flush=True)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for s in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(s, stop.set)
    await stop.wait()
    server.close()


if __name__ == '__main__':
    asyncio.run(main())
