#!/usr/bin/env python3
"""Load test of `stmc serve` (docs/reliability.md, "Load"): standard library only.

    tools/load/http_load.py --port 8080 [--clients 100] [--seconds 30] [--slow 50]

Runs at the same time, for --seconds:
  * --clients keep-alive clients, each sending GET /api/health and POST /api/plan (a two-prompt
    timeline) in turn as fast as the server answers;
  * --slow slowloris clients: each opens a connection, sends part of a request head and then
    one byte every second, and reconnects when the server closes it;
  * a prober: a fresh connection every 50 ms with GET /api/health, timed from connect to the
    last byte of the answer (what a health check sees).
Then fills the job queue (POST /api/jobs until 503) and probes health while it is full, and
cancels the jobs. Prints one JSON object: per endpoint the count, errors and p50/p90/p99/max
latency in ms, the prober's, the slow clients' reconnects, and the queue-full phase.
"""
import argparse
import asyncio
import json
import time

PLAN_BODY = json.dumps({
    "timeline": {"tracks": [
        {"intervals": [{"text": "walk forward", "start": 0, "end": 6, "bodyparts": ["legs"]}]},
        {"intervals": [{"text": "wave the right hand", "start": 2, "end": 4,
                        "bodyparts": ["right arm"]}]}]}}).encode()
JOB_BODY = json.dumps({
    "timeline": {"tracks": [{"intervals": [
        {"text": "walk forward", "start": 0, "end": 20, "bodyparts": ["legs"]}]}]},
    "options": {"steps": 100}}).encode()


def percentiles(xs):
    if not xs:
        return {}
    xs = sorted(xs)
    pick = lambda q: round(xs[min(len(xs) - 1, int(q * len(xs)))], 2)
    return {"p50_ms": pick(0.50), "p90_ms": pick(0.90), "p99_ms": pick(0.99),
            "max_ms": round(xs[-1], 2)}


async def read_response(reader):
    head = await reader.readuntil(b"\r\n\r\n")
    status = int(head[9:12])
    length = 0
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            length = int(line.split(b":", 1)[1])
    body = await reader.readexactly(length) if length else b""
    return status, body, b"connection: close" in head.lower()


def request(method, path, body=b""):
    head = f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n"
    if body:
        head += f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n"
    return head.encode() + b"\r\n" + body


async def client(host, port, stop, stats):
    reader = writer = None
    turn = 0
    while time.monotonic() < stop:
        name, req = (("health", request("GET", "/api/health")) if turn % 2 == 0 else
                     ("plan", request("POST", "/api/plan", PLAN_BODY)))
        turn += 1
        t0 = time.monotonic()
        try:
            if writer is None:
                reader, writer = await asyncio.open_connection(host, port)
            writer.write(req)
            await writer.drain()
            status, _, close = await asyncio.wait_for(read_response(reader), 30)
            ok = status == 200
            if close:  # the server ends keep-alive after 1000 requests: reconnect
                writer.close()
                reader = writer = None
        except Exception:
            ok = False
            if writer is not None:
                writer.close()
            reader = writer = None
        ms = (time.monotonic() - t0) * 1000
        s = stats[name]
        s["latencies"].append(ms)
        if not ok:
            s["errors"] += 1
    if writer is not None:
        writer.close()


async def slow_client(host, port, stop, stats):
    while time.monotonic() < stop:
        try:
            reader, writer = await asyncio.open_connection(host, port)
            writer.write(b"POST /api/plan HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 64\r\n")
            await writer.drain()
            while time.monotonic() < stop:
                await asyncio.sleep(1.0)
                writer.write(b"X")
                await writer.drain()
                if reader.at_eof():
                    break
            writer.close()
        except Exception:
            pass
        stats["slow_reconnects"] += 1
        await asyncio.sleep(0.1)


async def probe_once(host, port):
    t0 = time.monotonic()
    try:
        reader, writer = await asyncio.open_connection(host, port)
        writer.write(request("GET", "/api/health"))
        await writer.drain()
        status, _, _ = await asyncio.wait_for(read_response(reader), 5)
        writer.close()
        return (time.monotonic() - t0) * 1000, status == 200
    except Exception:
        return (time.monotonic() - t0) * 1000, False


async def prober(host, port, stop, out):
    while time.monotonic() < stop:
        ms, ok = await probe_once(host, port)
        out["latencies"].append(ms)
        out["errors"] += 0 if ok else 1
        await asyncio.sleep(0.05)


async def queue_full(host, port, seconds):
    ids, status = [], 202
    reader, writer = await asyncio.open_connection(host, port)
    while status == 202 and len(ids) < 1000:
        writer.write(request("POST", "/api/jobs", JOB_BODY))
        await writer.drain()
        status, body, _ = await read_response(reader)
        if status == 202:
            ids.append(json.loads(body)["id"])
    full_status = status
    writer.close()
    probe = {"latencies": [], "errors": 0}
    await prober(host, port, time.monotonic() + seconds, probe)
    reader, writer = await asyncio.open_connection(host, port)  # the first one idled out
    for i in ids:
        writer.write(request("POST", f"/api/jobs/{i}/cancel"))
        await writer.drain()
        await read_response(reader)
    writer.close()
    return {"jobs_accepted": len(ids), "next_submit_status": full_status,
            "health_while_full": {"count": len(probe["latencies"]), "errors": probe["errors"],
                                  **percentiles(probe["latencies"])}}


async def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--clients", type=int, default=100)
    ap.add_argument("--slow", type=int, default=50)
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--queue-seconds", type=float, default=5)
    a = ap.parse_args()
    stop = time.monotonic() + a.seconds
    stats = {"health": {"latencies": [], "errors": 0}, "plan": {"latencies": [], "errors": 0},
             "slow_reconnects": 0}
    probe = {"latencies": [], "errors": 0}
    t0 = time.monotonic()
    await asyncio.gather(*[client(a.host, a.port, stop, stats) for _ in range(a.clients)],
                         *[slow_client(a.host, a.port, stop, stats) for _ in range(a.slow)],
                         prober(a.host, a.port, stop, probe))
    wall = time.monotonic() - t0
    out = {"clients": a.clients, "slow_clients": a.slow, "seconds": round(wall, 1)}
    for name in ("health", "plan"):
        s = stats[name]
        out[name] = {"count": len(s["latencies"]), "errors": s["errors"],
                     "per_s": round(len(s["latencies"]) / wall, 1), **percentiles(s["latencies"])}
    out["health_probe_new_connection"] = {"count": len(probe["latencies"]),
                                          "errors": probe["errors"],
                                          **percentiles(probe["latencies"])}
    out["slow_reconnects"] = stats["slow_reconnects"]
    out["queue_full"] = await queue_full(a.host, a.port, a.queue_seconds)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    asyncio.run(main())
