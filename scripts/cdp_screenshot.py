#!/usr/bin/env python3
"""A PNG of a web page as headless Chromium renders it, taken over the Chrome DevTools protocol.

    cdp_screenshot.py URL OUT.png WAIT_S [WIDTH HEIGHT]

Starts its own Chromium (software WebGL through SwiftShader, a fresh profile, no network but
127.0.0.1: every other host name resolves to nothing), loads URL, waits WAIT_S seconds of wall
time (the Rerun web viewer fetches ~40 MB of wasm and then the recording; `--screenshot` with a
virtual-time budget returns before that), captures the viewport and stops the browser.
Needs the `chromium` package and the PyPI `websocket-client`.
"""
import base64
import json
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

import websocket

DEVTOOLS_PORT = 9222


def devtools_page(port, timeout_s=30.0):
    """The DevTools websocket URL of the browser's first page."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as r:
                tabs = json.load(r)
            return next(t["webSocketDebuggerUrl"] for t in tabs if t.get("type") == "page")
        except (OSError, StopIteration, ValueError):
            if time.monotonic() > deadline:
                raise SystemExit(f"no DevTools endpoint on 127.0.0.1:{port} after {timeout_s} s")
            time.sleep(0.3)


class Session:
    def __init__(self, ws_url):
        self.ws = websocket.create_connection(ws_url, timeout=120, suppress_origin=True)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise SystemExit(f"{method}: {reply['error']}")
                return reply.get("result", {})


def main():
    if len(sys.argv) not in (4, 6):
        raise SystemExit(__doc__)
    url, out, wait_s = sys.argv[1], sys.argv[2], float(sys.argv[3])
    width, height = (int(sys.argv[4]), int(sys.argv[5])) if len(sys.argv) == 6 else (1600, 1000)
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if not browser:
        raise SystemExit("chromium not found (apt-get install -y chromium)")
    profile = tempfile.mkdtemp(prefix="cdp-profile-")
    chrome = subprocess.Popen(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=angle", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", f"--user-data-dir={profile}", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
         "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
         f"--remote-debugging-port={DEVTOOLS_PORT}", "--remote-debugging-address=127.0.0.1",
         f"--window-size={width},{height}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        page = Session(devtools_page(DEVTOOLS_PORT))
        page.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
        page.call("Page.enable")
        page.call("Page.navigate", url=url)
        time.sleep(wait_s)
        shot = page.call("Page.captureScreenshot", format="png")
        with open(out, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
        print(f"{out}: {width}x{height} after {wait_s:.0f} s")
    finally:
        chrome.terminate()
        try:
            chrome.wait(timeout=15)
        except subprocess.TimeoutExpired:
            chrome.kill()
            chrome.wait()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
