#!/usr/bin/python3
"""The run gallery in a browser: renders/index.html and one scenario's page in headless Chromium.

    gallery_check.py RENDERS_DIR WORK_DIR [SCENARIO]

For each page: every <img> loaded (gallery.js sets data-images="loaded/total" on
<html>; --dump-dom prints the DOM after it ran), the video or its note shown as video.mp4 is
there or not, and a 1280x2000 screenshot that is a real picture (a PNG of that size, larger than
a blank page compresses to). Exit status 77 (ctest: skipped) when Chromium is not installed.
"""
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

SKIP = 77
WINDOW = (1280, 2000)
# a blank 1280x2000 page compresses to a few kB; the thumbnails and stills make hundreds
MIN_PNG_BYTES = 50_000
# virtual time the page gets for its images and video probe before the DOM dump (ms)
TIME_BUDGET_MS = 10_000
CHROMIUM_TIMEOUT_S = 180


def chromium():
    """The Chromium binary, or None."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run_chromium(binary, url, *args):
    """Runs headless Chromium on url with a fresh profile; returns its stdout."""
    profile = tempfile.mkdtemp(prefix="gallery-chromium-")
    try:
        cmd = [binary, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--user-data-dir=" + profile, "--window-size=%d,%d" % WINDOW, *args, url]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT_S)
        if out.returncode != 0:
            sys.exit("chromium failed (%d) on %s: %s" % (out.returncode, url, out.stderr[-2000:]))
        return out.stdout
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def check_dom(binary, page):
    """Every image loaded; the video shown if its file is there, else its note."""
    dom = run_chromium(binary, "file://" + page, "--virtual-time-budget=%d" % TIME_BUDGET_MS, "--dump-dom")
    with open(page) as f:
        expected = len(re.findall(r"<img\b", f.read()))
    m = re.search(r'<html[^>]*\bdata-images="(\d+)/(\d+)"', dom)
    if not m:
        sys.exit("%s: the page's script did not run (no data-images on <html>)" % page)
    loaded, total = int(m.group(1)), int(m.group(2))
    if total != expected or loaded != total or total == 0:
        sys.exit("%s: %d of %d images loaded (%d <img> in the file)" % (page, loaded, total, expected))
    video = re.search(r"<video\b[^>]*>", dom)
    if video:
        present = os.path.isfile(os.path.join(os.path.dirname(page), "video.mp4"))
        note_hidden = re.search(r'<p\b[^>]*id="no-video"[^>]*\bhidden', dom) is not None
        video_hidden = " hidden" in video.group(0)
        if (present, present) != (note_hidden, not video_hidden):
            sys.exit("%s: video.mp4 %s, yet the video is %s and its note %s" % (
                page, "present" if present else "absent", "hidden" if video_hidden else "shown",
                "hidden" if note_hidden else "shown"))
    print("%s: %d/%d images loaded%s" % (page, loaded, total, ", video or note as expected" if video else ""))


def check_screenshot(binary, page, png):
    """A screenshot of the page: a PNG of the window's size, not a blank one."""
    if os.path.exists(png):
        os.remove(png)
    run_chromium(binary, "file://" + page, "--virtual-time-budget=%d" % TIME_BUDGET_MS, "--screenshot=" + png)
    with open(png, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        sys.exit("%s: not a PNG" % png)
    size = struct.unpack(">II", data[16:24])
    if size != WINDOW or len(data) < MIN_PNG_BYTES:
        sys.exit("%s: %dx%d, %d bytes: expected %dx%d and at least %d bytes"
                 % (png, size[0], size[1], len(data), WINDOW[0], WINDOW[1], MIN_PNG_BYTES))
    print("%s: %dx%d, %d bytes" % (png, size[0], size[1], len(data)))


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    renders, work = os.path.abspath(argv[0]), os.path.abspath(argv[1])
    scenario = argv[2] if len(argv) == 3 else "serpenoid"
    binary = chromium()
    if not binary:
        print("gallery test skipped: Chromium is not installed (Debian: apt-get install chromium)")
        return SKIP
    os.makedirs(work, exist_ok=True)
    for name, page in (("index", os.path.join(renders, "index.html")),
                       (scenario, os.path.join(renders, scenario, "index.html"))):
        check_dom(binary, page)
        check_screenshot(binary, page, os.path.join(work, "gallery_%s.png" % name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
