"""The report page in a real browser (issue 15): headless Chromium opens ``index.html``.

Checked at two screens: a laptop (1280 x 800) and a phone (390 x 844). No console message, every
image loaded, the verdict (breach yes/no, onset, fault mode) on the first screen of the laptop,
and on the phone no horizontal scroll of the page body, no image wider than the screen and no
text below 12 px.

No Python package is needed: the page is put, unchanged, into two ``srcdoc`` iframes of those
sizes in a wrapper page whose one inline script measures them and writes its findings into the
DOM, which ``chromium --headless --dump-dom`` prints. (An iframe is the viewport its page lays
out in, media queries included; a headless window cannot be narrower than 500 px.) Console
messages come from Chromium's log (``--enable-logging=stderr``): the report has no script, so
any message at all is a fault. The harness itself is tested on a page broken on purpose.

Skipped, saying why, where Chromium is absent (``.ci/run`` installs the Debian package).
"""

from __future__ import annotations

import html as html_lib
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"

LAPTOP = (1280, 800)
PHONE = (390, 844)
MIN_FONT_PX = 12.0


def _chromium() -> str | None:
    for name in (os.environ.get("SRBFDP_CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


CHROMIUM = _chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium not found: install the Debian packages chromium and chromium-driver "
           "(apt-get install chromium chromium-driver; .ci/run does it) or set SRBFDP_CHROMIUM",
)

# Runs in the wrapper page, after every frame has loaded: one JSON object per frame.
_PROBE = r"""
<script>
function measure(frame) {
  const d = frame.contentDocument, win = frame.contentWindow;
  const w = win.innerWidth, h = win.innerHeight;
  const imgs = [...d.images];
  const v = d.getElementById('verdict');
  const box = v ? v.getBoundingClientRect() : null;
  const facts = v ? [...v.querySelectorAll('dt')].map(dt => {
    const r = dt.getBoundingClientRect(); return {label: dt.textContent.trim(), bottom: r.bottom}; }) : [];
  const small = [];
  let minFont = Infinity;
  for (const el of d.body.querySelectorAll('*')) {
    const own = [...el.childNodes].some(n => n.nodeType === 3 && n.textContent.trim());
    const r = el.getBoundingClientRect();
    if (!own || r.width === 0 || r.height === 0) continue;  // only text a reader sees
    const px = parseFloat(win.getComputedStyle(el).fontSize);
    minFont = Math.min(minFont, px);
    if (px < MIN_FONT) small.push(el.tagName.toLowerCase() + ' ' + px + 'px: ' + el.textContent.trim().slice(0, 40));
  }
  return {
    viewport: [w, h],
    scroll_width: d.documentElement.scrollWidth,
    body_scroll_width: d.body.scrollWidth,
    images: imgs.length,
    broken_images: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt || i.src.slice(0, 40)),
    image_widths: imgs.map(i => i.getBoundingClientRect().width),
    verdict: box ? {top: box.top, bottom: box.bottom, shown: v.offsetHeight > 0 &&
                    win.getComputedStyle(v).visibility !== 'hidden',
                    headline: (v.querySelector('.headline') || v).textContent.trim(), facts: facts} : null,
    min_font_px: minFont === Infinity ? null : minFont,
    small_text: small.slice(0, 10),
  };
}
window.addEventListener('load', () => {
  const out = [...document.querySelectorAll('iframe')].map(measure);
  const pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
""".replace("MIN_FONT", repr(MIN_FONT_PX))


def open_in_browser(page: str, tmp: Path) -> tuple[dict, dict, list[str]]:
    """(laptop findings, phone findings, console lines) of the page ``page`` (HTML text)."""
    frames = "\n".join(
        f'<iframe width="{w}" height="{h}" srcdoc="{html_lib.escape(page, quote=True)}"></iframe>'
        for w, h in (LAPTOP, PHONE)
    )
    wrapper = tmp / "browser_probe.html"
    wrapper.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><style>body{margin:0} iframe{border:0;display:block}'
        f"</style></head><body>{frames}{_PROBE}</body></html>",
        encoding="utf-8",
    )
    profile = tmp / "chromium-profile"  # its own profile: other Chromium processes on the machine do not matter
    cmd = [
        CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
        "--disable-extensions", "--hide-scrollbars", f"--user-data-dir={profile}", "--window-size=1400,1800",
        "--enable-logging=stderr", "--v=0", "--virtual-time-budget=15000", "--dump-dom", wrapper.as_uri(),
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="probe">(.*?)</pre>', run.stdout, re.S)
    assert found, f"the browser wrote no findings (exit {run.returncode}); its log ends:\n{run.stderr[-2000:]}"
    laptop, phone = json.loads(html_lib.unescape(found.group(1)))
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    return laptop, phone, console


def page_faults(laptop: dict, phone: dict, console: list[str]) -> list[str]:
    """Every way the page fails the reader, one line each; empty when it passes."""
    faults = [f"console: {line}" for line in console]
    for name, got, (w, h) in (("laptop", laptop, LAPTOP), ("phone", phone, PHONE)):
        if got["viewport"] != [w, h]:
            faults.append(f"{name}: the page was laid out at {got['viewport']}, not {w} x {h}")
        faults += [f"{name}: image {b} did not load" for b in got["broken_images"]]
        faults += [f"{name}: an image is {x:.0f} px wide on a {w} px screen" for x in got["image_widths"] if x > w]
        v = got["verdict"]
        if v is None or not v["shown"]:
            faults.append(f"{name}: no visible verdict")
    v = laptop["verdict"]
    if v is not None and not (0 <= v["top"] and v["bottom"] <= LAPTOP[1]):
        faults.append(f"laptop: the verdict spans {v['top']:.0f}-{v['bottom']:.0f} px, "
                      f"not within the first {LAPTOP[1]} px")
    if phone["scroll_width"] > PHONE[0] or phone["body_scroll_width"] > PHONE[0]:
        faults.append(f"phone: the page is {max(phone['scroll_width'], phone['body_scroll_width'])} px wide "
                      f"on a {PHONE[0]} px screen (horizontal scroll)")
    faults += [f"phone: text below {MIN_FONT_PX:g} px: {s}" for s in phone["small_text"]]
    return faults


# ---------------------------------------------------------------- the harness finds faults


def test_the_harness_finds_a_broken_page(tmp_path):
    bad = """<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>
    <div style="height: 1500px">tall header</div>
    <section id="verdict"><p class="headline">NO BREACH</p><dl><dt>Fault mode</dt><dd>x</dd></dl></section>
    <img src="data:image/png;base64,AAAA" alt="broken.png">
    <div style="width: 900px">a wide table</div>
    <p style="font-size: 9px">tiny print</p>
    <script>console.error("a console error");</script>
    </body></html>"""
    laptop, phone, console = open_in_browser(bad, tmp_path)
    faults = page_faults(laptop, phone, console)
    text = "\n".join(faults)
    for expected in ("console:", "image broken.png did not load", "laptop: the verdict spans",
                     "phone: the page is", "phone: text below 12 px: p 9px: tiny print"):
        assert expected in text, f"the harness missed {expected!r}; it found:\n{text}"


# ---------------------------------------------------------------- real reports


def _analyze(firing: Path, motor: Path, out: Path) -> Path:
    from srbfdp.commands.analyze import analyze

    analyze(firing, motor_path=motor, out=out)
    return out


CASES = {
    # a sample firing with a forward-closure breach in its truth file
    "sample forward_breach": (ROOT / "sample_firings" / "forward_breach.csv", ROOT / "sample_firings" / "motor.yaml"),
    # a nominal real firing read in psig and lbf (raider_ttu fire3: throat 0.344 in, as in the config)
    "real raider_ttu fire3": (REALDATA / "raider_ttu" / "fire3.csv", ROOT / "configs" / "raider_ttu.yaml"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_report_reads_well_in_a_browser(case, tmp_path):
    firing, motor = CASES[case]
    if not firing.exists():
        pytest.skip(f"{firing.name} is absent (shared/realdata)")
    out = _analyze(firing, motor, tmp_path / "report")
    page = (out / "index.html").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    laptop, phone, console = open_in_browser(page, tmp_path)

    faults = page_faults(laptop, phone, console)
    assert faults == [], f"{case}: the page fails its reader:\n" + "\n".join(faults)
    assert laptop["images"] == len(list((out / "plots").glob("*.png"))) == 4, \
        f"{case}: expected the 4 plots on the page, got {laptop['images']}"
    # the first screen says what summary.json says: breach yes/no, onset and fault mode
    v = laptop["verdict"]
    detected = summary["breach"]["detected"]
    assert v["headline"].startswith("CASE BREACH" if detected else "NO "), \
        f"{case}: headline {v['headline']!r} against breach.detected = {detected}"
    labels = {f["label"]: f["bottom"] for f in v["facts"]}
    for label in ("Onset", "Fault mode"):
        assert label in labels and labels[label] <= LAPTOP[1], f"{case}: {label!r} not on the first screen: {labels}"
    assert phone["min_font_px"] >= MIN_FONT_PX
