#!/usr/bin/env python3
"""report.html of `testbench suite --video` in a real browser (headless chromium).

Usage: report_browser_test.py TESTBENCH SOURCE_DIR SCRATCH_DIR

Runs the suite over tests/suite/scenarios/ (one scenario passes, one fails)
with figures and small videos, then loads OUT/report.html from file:// in
headless chromium through its DevTools protocol and checks: no console
errors, uncaught exceptions or failed loads; every <img> loaded (complete,
with a natural size); every <video> reached readyState >= 1 (its metadata
decoded). The same checks must find the faults of a broken copy of the page
(a missing image, a missing video, a console error), so that a checker that
sees nothing cannot pass. The WebSocket client is the few lines the
protocol needs (RFC 6455: one text frame a message), standard library only.
"""
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

TIMEOUT_S = 40.0  # the whole browser check; chromium starts in a few seconds


class WebSocket:
    def __init__(self, url):
        assert url.startswith("ws://"), url
        host_port, path = url[len("ws://"):].split("/", 1)
        host, port = host_port.split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=TIMEOUT_S)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise RuntimeError("websocket closed during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError("websocket handshake refused: " + head.decode(errors="replace"))

    def _exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise RuntimeError("websocket closed")
            data += chunk
        return data

    def send(self, text):
        payload = text.encode()
        n = len(payload)
        header = bytes([0x81])  # FIN, text
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def recv(self):
        message = b""
        while True:
            b0, b1 = self._exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._exact(8))[0]
            mask = self._exact(4) if b1 & 0x80 else None
            data = self._exact(n)
            if mask:
                data = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
            opcode = b0 & 0x0F
            if opcode == 0x8:
                raise RuntimeError("websocket closed by the browser")
            if opcode in (0x9, 0xA):  # ping, pong: not used by DevTools
                continue
            message += data
            if b0 & 0x80:
                return message.decode()


class Page:
    """One page target of the browser, its events gathered as they come."""

    def __init__(self, ws_url):
        self.ws = WebSocket(ws_url)
        self.next_id = 0
        self.events = []

    def call(self, method, **params):
        self.next_id += 1
        mine = self.next_id
        self.ws.send(json.dumps({"id": mine, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == mine:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]
            if "method" in msg:
                self.events.append(msg)

    def wait_for(self, method, deadline):
        while time.monotonic() < deadline:
            for e in self.events:
                if e["method"] == method:
                    return
            self.events.append(json.loads(self.ws.recv()))
        raise RuntimeError(f"timed out waiting for {method}")

    def errors(self):
        """Console errors, uncaught exceptions and failed loads so far."""
        found = []
        for e in self.events:
            p = e.get("params", {})
            if e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                found.append("console." + p["type"] + ": " +
                             " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif e["method"] == "Runtime.exceptionThrown":
                found.append("exception: " + p["exceptionDetails"].get("text", ""))
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                found.append("log: " + p["entry"]["text"] + " " + p["entry"].get("url", ""))
            elif e["method"] == "Network.loadingFailed":
                found.append("load failed: " + p.get("errorText", ""))
        return found


# Evaluated in the page once it has loaded: waits (up to its own timeout)
# for every video to reach readyState >= 1 or fail, then reports each
# image and video.
PAGE_CHECK = """
new Promise((resolve) => {
  const videos = Array.from(document.querySelectorAll('video'));
  const settled = (v) => v.readyState >= 1 || v.error !== null;
  const report = () => resolve(JSON.stringify({
    images: Array.from(document.images).map((i) => ({src: i.getAttribute('src'), complete: i.complete,
                                                      width: i.naturalWidth, height: i.naturalHeight})),
    videos: videos.map((v) => ({src: v.getAttribute('src'), readyState: v.readyState,
                                 error: v.error ? v.error.code : null, duration: v.duration})),
    rows: document.querySelectorAll('#scenarios tbody tr').length,
    expectationRows: document.querySelectorAll('table.expectations tbody tr').length,
    links: Array.from(document.links).map((a) => a.getAttribute('href')),
  }));
  const started = Date.now();
  const poll = () => {
    if (videos.every(settled) || Date.now() - started > 20000) return report();
    setTimeout(poll, 100);
  };
  poll();
})
"""


def check_page(port, path):
    """Opens `path` in a new tab; returns (page facts, errors)."""
    req = urllib.request.Request(f"http://127.0.0.1:{port}/json/new?about:blank", method="PUT")
    with urllib.request.urlopen(req, timeout=10) as r:
        target = json.loads(r.read())
    page = Page(target["webSocketDebuggerUrl"])
    for domain in ("Runtime", "Log", "Page", "Network"):
        page.call(domain + ".enable")
    page.call("Page.navigate", url="file://" + os.path.abspath(path))
    page.wait_for("Page.loadEventFired", time.monotonic() + TIMEOUT_S)
    result = page.call("Runtime.evaluate", expression=PAGE_CHECK, awaitPromise=True, returnByValue=True,
                       timeout=int(TIMEOUT_S * 1000))
    if "exceptionDetails" in result:
        raise RuntimeError("the page check threw: " + json.dumps(result["exceptionDetails"]))
    facts = json.loads(result["result"]["value"])
    page.call("Runtime.evaluate", expression="0")  # collects events that came meanwhile
    return facts, page.errors()


def problems(facts, errors):
    found = list(errors)
    for i in facts["images"]:
        if not i["complete"] or i["width"] == 0 or i["height"] == 0:
            found.append(f"image not loaded: {i['src']}")
    for v in facts["videos"]:
        if v["readyState"] < 1:
            found.append(f"video not loaded (readyState {v['readyState']}, error {v['error']}): {v['src']}")
    return found


def start_chromium(profile):
    proc = subprocess.Popen(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                             "--no-default-browser-check", "--mute-audio", f"--user-data-dir={profile}",
                             "--remote-debugging-port=0", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    port_file = os.path.join(profile, "DevToolsActivePort")
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        if os.path.exists(port_file):
            lines = open(port_file).read().split("\n")
            if lines and lines[0].strip():
                return proc, int(lines[0])
        if proc.poll() is not None:
            raise RuntimeError(f"chromium exited with status {proc.returncode}")
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("chromium did not open its DevTools port")


def main():
    testbench, source, scratch = sys.argv[1:4]
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    out = os.path.join(scratch, "suite")
    run = subprocess.run([testbench, "suite", os.path.join(source, "tests/suite/scenarios"), "--out", out,
                          "--video", "--width", "320", "--height", "180", "--fps", "10", "--jobs", "2"],
                         capture_output=True, text=True)
    print(run.stdout + run.stderr)
    failures = []
    if run.returncode != 1:  # too_strict fails
        failures.append(f"testbench suite exited {run.returncode}, not 1")
    report = os.path.join(out, "report.html")

    # The broken copy beside it: a missing image, a missing video and a
    # console error, each of which the checks must see.
    broken = os.path.join(out, "broken.html")
    html = open(report).read()
    html = html.replace("</body>", '<img src="no_such.png" alt="missing"><video preload="metadata" '
                        'src="no_such.mp4"></video><script>console.error("planted");</script></body>')
    open(broken, "w").write(html)

    profile = tempfile.mkdtemp(prefix="chromium-", dir=scratch)
    proc, port = start_chromium(profile)
    try:
        facts, errors = check_page(port, report)
        broken_facts, broken_errors = check_page(port, broken)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    print("report.html:", json.dumps(facts, indent=1))
    found = problems(facts, errors)
    failures += [f"report.html: {p}" for p in found]
    # Two scenarios: two rows, two figures and a video each, the expectations
    # of both (two each), links to each one's log.csv and summary.json.
    if facts["rows"] != 2:
        failures.append(f"report.html: {facts['rows']} scenario rows, not 2")
    if facts["expectationRows"] != 4:
        failures.append(f"report.html: {facts['expectationRows']} expectation rows, not 4")
    if len(facts["images"]) != 4:
        failures.append(f"report.html: {len(facts['images'])} images, not 4")
    if len(facts["videos"]) != 2:
        failures.append(f"report.html: {len(facts['videos'])} videos, not 2")
    for name in ("balance", "too_strict"):
        for f in ("log.csv", "summary.json"):
            if f"{name}/{f}" not in facts["links"]:
                failures.append(f"report.html: no link to {name}/{f}")
    missed = []
    broken_found = " | ".join(problems(broken_facts, broken_errors))
    for planted in ("no_such.png", "no_such.mp4", "planted"):
        if planted not in broken_found:
            missed.append(planted)
    print("the broken copy:", broken_found)
    if missed:
        failures.append(f"the checks missed the broken page's {', '.join(missed)} (found: {broken_found})")
    with open(report) as f:
        page = f.read()
    for remote in ("http://", "https://", "//cdn"):
        if remote in page:
            failures.append(f"report.html refers to {remote}: not self-contained")
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print(f"PASS: report.html: {len(facts['images'])} images and {len(facts['videos'])} videos loaded, "
              f"no console errors; the broken copy's 3 faults found")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
