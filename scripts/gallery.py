#!/usr/bin/python3
"""Writes the run gallery: renders/index.html and renders/<scenario>/index.html, static HTML.

    scripts/gallery.py [--renders DIR] [--check]

From every DIR/<scenario>/summary.json (default DIR: renders/): an overview table (one row per
scenario: a thumbnail of final.png, what it shows, status, headline numbers) and one page per
scenario (its final still, its stills, errors.png, video.mp4, every headline number). Pages
link to files in their folder (and the shared renders/gallery.css and gallery.js) only, so a
browser opens them from disk. video.mp4 is not committed: the page shows a note where it is
absent. A tiny script (gallery.js, no framework) marks on <html> how many images loaded
(data-images="loaded/total"), for tests/gallery_check.py. The output depends
on the summaries alone (no timestamp, no file probing): a rerun writes the same bytes.
--check writes nothing and exits 1 if a file differs from the one it would write.
Standard library only (Debian's /usr/bin/python3).
"""
import argparse
import glob
import html
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scenario_table import g  # noqa: E402  (one number format for the tables and the gallery)

# the headline numbers the overview shows of each scenario (its page shows them all)
OVERVIEW_NUMBERS = 4

# renders/gallery.css, which every page links
STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
h1 { margin-bottom: 0.2em; }
table { border-collapse: collapse; width: 100%; }
th, td { border-bottom: 1px solid #ddd; padding: 0.5em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; }
td.thumb img { width: 240px; height: auto; display: block; }
dl { display: grid; grid-template-columns: max-content auto; gap: 0.15em 1em; margin: 0; }
dt { color: #555; }
dd { margin: 0; font-variant-numeric: tabular-nums; }
.status { font-weight: bold; padding: 0.1em 0.5em; border-radius: 0.3em; }
.status.ok { background: #d8f5d8; color: #135c13; }
.status.bad { background: #fbd8d8; color: #7a1010; }
figure { margin: 1em 0; }
figure img, video { max-width: 100%; height: auto; border: 1px solid #ddd; }
.stills { display: grid; grid-template-columns: repeat(2, 1fr); gap: 1em; }
.note { background: #fff7d6; border: 1px solid #e8d890; padding: 0.6em; }
"""

# renders/gallery.js, which every page loads in its <head>: counts the images that loaded; shows the video's note instead of the video when its file fails
# to load or to play (the error listener is registered before the <video> is parsed)
SCRIPT = """
var videoFailed = false;
function showVideoOrNote() {
  var video = document.querySelector("video"), note = document.getElementById("no-video");
  if (!video || !note) return;
  video.hidden = videoFailed;
  note.hidden = !videoFailed;
}
document.addEventListener("error", function (ev) {
  if (ev.target.tagName !== "SOURCE" && ev.target.tagName !== "VIDEO") return;
  videoFailed = true;
  showVideoOrNote();
}, true);
document.addEventListener("DOMContentLoaded", showVideoOrNote);
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  }
  document.documentElement.setAttribute("data-images", ok + "/" + imgs.length);
});
"""


def e(x):
    """Text escaped for HTML (quotes too: it also goes into attributes)."""
    return html.escape(str(x), quote=True)


def yes_no(flag):
    return "yes" if flag else "no"


def static_numbers(s):
    """A static scenario's headline numbers: the solve, then the simulated run's end."""
    sol, fin, sim = s["solver"], s["final"], s["sim"]
    gravity = ("on, compensated" if sim["gravity_compensation"] else "on") if sim["gravity"] else "off"
    numbers = [
        ("every junction met", yes_no(sol["all_constraints_met"])),
        ("shape RMS", g(sol["shape"]["rms"])),
        ("final tip error", g(fin["tip_error"])),
        ("settling time (s)", g(s["settling_time"])),
        ("robot", "%d joints, %d modules" % (len(sol["q"]), len(sol["modules"]))),
        ("solver tip error", g(sol["tip_error"])),
        ("max junction error", g(max(m["junction_pos_error"] for m in sol["modules"]))),
        ("final tip goal error", g(fin["tip_goal_error"])),
        ("gravity", gravity),
        ("faults", len(s.get("faults", []))),
    ]
    for k, m in enumerate(s.get("tip_moves", [])):
        numbers.append(("tip move %d at %g s" % (k + 1, m["start"]),
                        "%s, tip goal error %s" % (m["status"], g(m["tip_goal_error"]))))
    return numbers


def moving_numbers(s):
    """A moving scenario's headline numbers: the control ticks, kinematic and simulated."""
    c, t, lag = s["control"], s["ticks"], s.get("tracking_lag") or {}
    return [
        ("ticks with every junction met", "%.1f %% of %d" % (100.0 * c["all_met_ticks"] / c["ticks"], c["ticks"])),
        ("simulated shape RMS median / worst", "%s / %s" % (g(t["shape_rms"]["median"]), g(t["shape_rms"]["worst"]))),
        ("worst kinematic tip error", g(t["kin_tip_error"]["worst"])),
        ("tracking lag (s)", g(lag.get("seconds"))),
        ("motion", s["motion"]),
        ("control", "%g Hz, %d ticks, rechosen %d" % (c["rate_hz"], c["ticks"], c["rechosen"])),
        ("kinematic shape RMS median / worst", "%s / %s" % (g(t["kin_shape_rms"]["median"]),
                                                            g(t["kin_shape_rms"]["worst"]))),
        ("worst simulated shape max", g(t["shape_max"]["worst"])),
        ("simulated tip error median / worst", "%s / %s" % (g(t["tip_error"]["median"]), g(t["tip_error"]["worst"]))),
    ]


def headline(s):
    """The kind of a scenario and its headline numbers, most telling first."""
    if "motion" in s:
        return "moving", moving_numbers(s)
    return "static", static_numbers(s)


def status_badge(s):
    cls = "ok" if s["status"] == "ok" else "bad"
    return '<span class="status %s">%s</span>' % (cls, e(s["status"]))


def numbers_list(numbers):
    return "<dl>" + "".join("<dt>%s</dt><dd>%s</dd>" % (e(k), e(v)) for k, v in numbers) + "</dl>"


def page(title, body, top):
    """A whole HTML document linking gallery.css and gallery.js in top (the renders folder)."""
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            "<title>%s</title>\n<link rel=\"stylesheet\" href=\"%sgallery.css\">\n"
            "<script src=\"%sgallery.js\"></script>\n</head>\n<body>\n%s</body>\n</html>\n"
            % (e(title), top, top, body))


def figure(src, alt, caption):
    return ('<figure><img src="%s" alt="%s"><figcaption>%s</figcaption></figure>\n'
            % (e(src), e(alt), e(caption)))


def video_block(s):
    """The <video> of the run, with the note a browser shows in its place when the file is absent."""
    video = s["outputs"].get("video")
    if not video:
        return "<p>This run wrote no video.</p>\n"
    return ('<video controls preload="metadata" width="1280"><source src="%s" type="video/mp4"></video>\n'
            '<p class="note" id="no-video">%s is not here: videos are not committed. '
            '<code>scripts/run.sh %s</code> writes it.</p>\n'
            % (e(video), e(video), e(s["scenario"])))


def scenario_page(s):
    """renders/<scenario>/index.html: stills, error plot, video and every headline number."""
    name, out = s["scenario"], s["outputs"]
    kind, numbers = headline(s)
    body = ['<p><a href="../index.html">&larr; all runs</a></p>\n',
            "<h1>%s</h1>\n<p>%s</p>\n" % (e(name), e(s["description"])),
            "<p>%s run, status %s; <a href=\"summary.json\">summary.json</a>, scenario "
            "<code>scenarios/%s.yaml</code></p>\n" % (e(kind), status_badge(s), e(name)),
            "<h2>Headline numbers</h2>\n", numbers_list(numbers), "\n<h2>Final state</h2>\n",
            figure(out["final"], name + ": the robot at the end of the run",
                   "The end of the run, top and side views.")]
    if out.get("stills"):
        body.append('<h2>Stills</h2>\n<div class="stills">\n')
        body += [figure(st["file"], "%s at t = %g s" % (name, st["time"]), "t = %g s" % st["time"])
                 for st in out["stills"]]
        body.append("</div>\n")
    if out.get("errors_plot"):
        body += ["<h2>Errors against time</h2>\n",
                 figure(out["errors_plot"], name + ": errors against time",
                        "Tip, junction and shape errors (log scale).")]
    body += ["<h2>Video</h2>\n", video_block(s)]
    return page("hyperfit: " + name, "".join(body), "../")


def overview_row(s):
    name = s["scenario"]
    kind, numbers = headline(s)
    return ('<tr><td class="thumb"><a href="%s/index.html"><img src="%s/%s" alt="%s: final state"></a></td>'
            '<td><a href="%s/index.html">%s</a><br>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>\n'
            % (e(name), e(name), e(s["outputs"]["final"]), e(name), e(name), e(name), e(kind),
               e(s["description"]), status_badge(s), numbers_list(numbers[:OVERVIEW_NUMBERS])))


def overview_page(summaries):
    """renders/index.html: one row per scenario."""
    body = ("<h1>hyperfit runs</h1>\n<p>Every shipped scenario as <code>scripts/run.sh</code> last ran it "
            "(<code>renders/&lt;scenario&gt;/summary.json</code>); a row opens the scenario's page. Lengths in "
            "the model's units.</p>\n<table>\n<tr><th>final state</th><th>scenario</th><th>what it shows</th>"
            "<th>status</th><th>headline numbers</th></tr>\n"
            + "".join(overview_row(s) for s in summaries) + "</table>\n")
    return page("hyperfit runs", body, "")


def pages(renders):
    """Every file to write: {path: text}."""
    summaries = []
    for path in sorted(glob.glob(os.path.join(renders, "*", "summary.json"))):
        with open(path) as f:
            summaries.append(json.load(f))
    out = {os.path.join(renders, "gallery.css"): STYLE.lstrip("\n"),
           os.path.join(renders, "gallery.js"): SCRIPT.lstrip("\n"),
           os.path.join(renders, "index.html"): overview_page(summaries)}
    for s in summaries:
        out[os.path.join(renders, s["scenario"], "index.html")] = scenario_page(s)
    return out


def main(argv):
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--renders", default=os.path.join(root, "renders"))
    parser.add_argument("--check", action="store_true", help="exit 1 if a page is out of date")
    args = parser.parse_args(argv)
    stale = []
    for path, text in pages(args.renders).items():
        old = open(path).read() if os.path.isfile(path) else None
        if old == text:
            continue
        if args.check:
            stale.append(os.path.relpath(path))
        else:
            with open(path, "w") as f:
                f.write(text)
    if stale:
        print("gallery out of date (run scripts/gallery.py): " + " ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
