"""Screenshots of each scene's Rerun log in the web viewer, for docs/logging.md
(docs/images/<scene>.png).  ``make screenshots`` runs it.

For each scene: one representative run is logged to a temporary ``.rrd`` (the runs below),
Rerun's web viewer app (``rerun --serve-web``, bound to 127.0.0.1 on free ports) opens it
from a local HTTP server (``?url=http://.../scene.rrd``) in headless Chromium (Debian's
``/usr/bin/chromium``, or ``CHROMIUM``; driven by the Python ``playwright`` package; no
browser is downloaded; WebGL through SwiftShader, no GPU needed); the view is shot as
opened (our blueprint: paused, the cursor at the first contact) and, for the late shots, the
cursor moved by a click on the time panel's track; the page is saved as a PNG (a 256-colour
palette, to keep it small).

Needs: ``apt-get install chromium`` (and chromium-driver), ``pip install playwright`` in
the venv (``make screenshots`` does the latter).  Prints one line per scene: the run, the
log, the window shown and the PNG written.

    .venv/bin/python scripts/screenshots.py [--out docs/images] [--scenes wet-pair,...]
"""
from __future__ import annotations

import argparse
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stokes_cradle.runners.record.live_viewer import stop_process_group

REPO = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")  #: the browser (make screenshots CHROMIUM=...)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader"]
#: scene -> (engine, preset, parameter values): a run that shows the scene's physics
RUNS = {
    "newtons-cradle": ("mujoco", None, {"v_imp": 0.5}),
    "stokes-cradle": ("mujoco", "hmu_cs_tk", {"v_imp": 1.38}),
    "wet-pair": ("mujoco", "fig6.2", {"St": 2, "start": "contact"}),
    "oblique-pendulum": ("mujoco", "fig6.2", {"St": 1.0, "theta0": 30}),
    "oblique-free": ("pybullet", "fig6.3", {"St": 0.1, "theta0": 30}),
}
#: extra shots of a scene's log with the time cursor moved later: png name -> (scene, fraction
#: of the since_contact timeline, i.e. of the time from first contact to the end of the run)
LATE = {
    "stokes-cradle-late": ("stokes-cradle", 0.97),   # both bridges ruptured (FS)
    "oblique-free-late": ("oblique-free", 0.9),     # the pair far from where it met: the follow camera
}
#: a sweep whose recordings open side by side (``sweep --log DIR``): scene, engine, varied
#: input, fixed values; shot with the recordings panel opened
SWEEP = ("wet-pair", "mujoco", {"St": [0.5, 2.0, 8.0]}, {"preset": "fig6.2"})
WIDTH, HEIGHT = 1600, 1000
#: the top bar's button that opens the left (recordings and blueprint) panel (px)
LEFT_PANEL_BUTTON = (1519, 17)
#: the time panel's track of the root entity (px, at WIDTH x HEIGHT; its ends are the
#: timeline's ends): a click there moves the time cursor (a click on the ruler above it
#: would set the time selection instead)
TRACK_Y, TRACK_X0, TRACK_X1 = 819, 201, 1569
WAIT_MS = int(os.environ.get('SCREENSHOT_WAIT_MS', '20000'))  #: the least wait after opening a log (ms)
MAX_WAIT_S = 240  #: the most (s): software WebGL on a busy machine is slow
STILL_S = 6  #: two captures this far apart (s) that are the same: the view has settled


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _log_run(scene: str, path: Path) -> dict:
    import stokes_cradle as sc
    from stokes_cradle.runners.record.view import collision_window

    engine, preset, values = RUNS[scene]
    r = sc.run(scene, engine=engine, preset=preset, log=path, **values)
    events = [(e["t"], e["pair"], e["event"]) for e in r.to_record()["events"] if e["t"] is not None]
    events.append((r.sim_time, "", "outcome"))
    window = collision_window(events, [0.0, r.sim_time])
    return {"result": r, "window": window}


class _FileServer:
    """A static HTTP server on 127.0.0.1 for the .rrd files (with the CORS header the
    web viewer's fetch needs), in a thread."""

    def __init__(self, folder: Path):
        import functools
        import http.server
        import threading

        class Handler(http.server.SimpleHTTPRequestHandler):
            def end_headers(self):
                self.send_header("Access-Control-Allow-Origin", "*")
                super().end_headers()

            def log_message(self, *args):
                pass

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(folder)))
        self.port = self.httpd.server_address[1]
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def _serve_viewer(web_port: int, grpc_port: int):
    """Rerun's web viewer (the app only: ``rerun --serve-web``), listening on 127.0.0.1."""
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    env = dict(os.environ, BROWSER="true")  # the CLI may try to open a browser: make that a no-op
    proc = subprocess.Popen([rerun, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
                             "--port", str(grpc_port)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env, start_new_session=True)
    deadline = time.time() + 30
    while time.time() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", web_port)) == 0:
                return proc
        time.sleep(0.2)
    stop_process_group(proc)
    raise RuntimeError(f"rerun --serve-web did not listen on 127.0.0.1:{web_port}")


def _capture(page, png: Path) -> None:
    """A PNG of the page through the DevTools protocol (Playwright's own screenshot waits
    for an idle frame, which a continuously repainting WebGL canvas may never give)."""
    import base64

    cdp = page.context.new_cdp_session(page)
    data = cdp.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": False})["data"]
    png.write_bytes(base64.b64decode(data))
    cdp.detach()


def _settle(page) -> float:
    """Wait until the page stops changing (s waited): the view opens paused, so once the
    file is loaded -- its final layout, sent at its end, applied -- and drawn, two captures
    :data:`STILL_S` apart are the same; at least :data:`WAIT_MS`, at most :data:`MAX_WAIT_S`
    (a large log loads for tens of seconds in software WebGL on a busy machine, showing
    the layout sent at its start meanwhile)."""
    import base64

    start = time.time()
    page.wait_for_timeout(WAIT_MS)
    cdp = page.context.new_cdp_session(page)
    last = None
    while time.time() - start < MAX_WAIT_S:
        shot = base64.b64decode(cdp.send("Page.captureScreenshot", {"format": "png"})["data"])
        if shot == last:
            break
        last = shot
        page.wait_for_timeout(STILL_S * 1000)
    cdp.detach()
    return time.time() - start


def _open(page, web_port: int, files: _FileServer, rrd: Path) -> float:
    """Open the log in a fresh page of the viewer (no state kept from the previous log);
    the seconds it took to settle."""
    url = f"http://127.0.0.1:{web_port}/?url=http%3A%2F%2F127.0.0.1%3A{files.port}%2F{rrd.name}&renderer=webgl"
    page.goto(url)
    return _settle(page)  # wasm start-up, the file loaded, the views drawn (slow in software)


def shoot(scene: str, out_dir: Path, tmp: Path, page, web_port: int, files: _FileServer) -> list[str]:
    """The scene's shot as the log opens (the cursor at first contact, paused) and its late
    shots (:data:`LATE`); one report line per PNG."""
    rrd = tmp / f"{scene}.rrd"
    info = _log_run(scene, rrd)
    lo, hi = info["window"]
    r = info["result"]
    lines = []
    shots = [(scene, None)] + [(name, f) for name, (s, f) in LATE.items() if s == scene]
    waited = _open(page, web_port, files, rrd)
    for name, fraction in shots:  # in time order: the late shots move the cursor on
        where = "as opened (first contact)"
        if fraction is not None:
            page.mouse.click(TRACK_X0 + fraction * (TRACK_X1 - TRACK_X0), TRACK_Y)
            waited = _settle(page)
            where = f"cursor at {fraction:.0%} of first contact..end"
        png = out_dir / f"{name}.png"
        _capture(page, png)
        _shrink(png)
        lines.append(f"{name:19s} {r.engine:9s} {r.outcome:16s} window {lo:.6f}-{hi:.6f} s of 0-{r.sim_time:.6f} s, "
                     f"{where} (settled after {waited:.0f} s)  -> {png.relative_to(REPO) if png.is_relative_to(REPO) else png} "
                     f"({png.stat().st_size / 1024:.0f} KiB)")
    return lines


def shoot_sweep(out_dir: Path, tmp: Path, page, web_port: int, files: _FileServer) -> str:
    """A sweep's recordings (one per point, :data:`SWEEP`) opened together (several ``url``
    parameters), the recordings panel opened: one report line."""
    from urllib.parse import quote

    import stokes_cradle as sc

    scene, engine, vary, fixed = SWEEP
    folder = tmp / "sweep"
    table = sc.sweep(scene, vary, engine=engine, out=tmp / "sweep.csv", log_dir=folder, progress=False, **fixed)
    logs = sorted(folder.glob("*.rrd"))
    urls = "&".join(f"url={quote(f'http://127.0.0.1:{files.port}/sweep/{p.name}', safe='')}" for p in logs)
    page.goto(f"http://127.0.0.1:{web_port}/?{urls}&renderer=webgl")
    _settle(page)
    page.mouse.click(*LEFT_PANEL_BUTTON)
    _settle(page)
    png = out_dir / f"sweep-{scene}.png"
    _capture(page, png)
    _shrink(png)
    outcomes = ", ".join(str(o) for o in table["outcome"])
    return (f"sweep-{scene:13s} {engine:9s} {len(logs)} recordings ({outcomes}) side by side  -> "
            f"{png.relative_to(REPO) if png.is_relative_to(REPO) else png} ({png.stat().st_size / 1024:.0f} KiB)")


def _shrink(png: Path) -> None:
    """Keep the PNG small for the repository: a 256-colour palette (the viewer's flat UI
    loses nothing visible), when Pillow is there."""
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small.save(png, optimize=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(REPO / "docs" / "images"), help="folder for the PNGs")
    ap.add_argument("--scenes", default=",".join(RUNS), help="comma-separated scenes")
    ap.add_argument("--no-sweep", dest="sweep", action="store_false", help="leave out the sweep's shot")
    args = ap.parse_args(argv)
    if not (Path(CHROMIUM).is_file() or shutil.which(CHROMIUM)):
        print(f"screenshots: no browser at CHROMIUM={CHROMIUM}: apt-get install chromium, or set CHROMIUM to its path",
              file=sys.stderr)
        return 2
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("screenshots: the playwright package is missing: .venv/bin/pip install playwright", file=sys.stderr)
        return 2
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    scenes = [s for s in args.scenes.split(",") if s]
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        tmp = Path(tmp)
        ctx = pw.chromium.launch_persistent_context(str(tmp / "profile"), executable_path=CHROMIUM, headless=True,
                                                    args=CHROMIUM_ARGS, viewport={"width": WIDTH, "height": HEIGHT})
        page = ctx.new_page()
        files = _FileServer(tmp)
        web, grpc = _free_port(), _free_port()
        viewer = _serve_viewer(web, grpc)
        try:
            for scene in scenes:
                for line in shoot(scene, out_dir, tmp, page, web, files):
                    print(line, flush=True)
            if args.sweep:
                print(shoot_sweep(out_dir, tmp, page, web, files), flush=True)
        finally:
            ctx.close()
            files.close()
            stop_process_group(viewer)  # the rerun wrapper and the server it started
    return 0


if __name__ == "__main__":
    sys.exit(main())
