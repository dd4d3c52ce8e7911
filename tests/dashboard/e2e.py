#!/usr/bin/env python3
"""Browser end-to-end test of the cranetwin dashboard.

Drives Debian's chromium (headless, through Playwright for Python) against a
running `cranetwin serve`: the fleet page, creating a twin through the form
(a validation error beside its field first), a realtime transfer watched
live with the twin's Runs table, the run page with its metrics, plots,
drag-to-zoom, the readout under the pointer and CSV download, the compare
view reached from the run page (and on the service clock),
the controller editor (saved, malformed, refused), a long transfer started
from the keyboard only and watched for 20 s (JS heap and DOM node count
flat, animation frames smooth) then cancelled, the fleet's filters, a
twin on a TSS1 feed through the form, deleting a run and a twin (a
dismissed confirmation first, which changes nothing), and the runs page
with its filters.
Screenshots go to the artifacts folder; the measured numbers to the log.

    python3 tests/dashboard/e2e.py --base http://127.0.0.1:PORT --artifacts DIR

Exits 0 when every step passes, 1 with the failed step, its reason, the
page's URL and the browser console otherwise (and `failure.png`). Needs
`bash .ci/install-test-deps` once (chromium and Playwright; no browser
download: Playwright drives the system chromium).
"""

import argparse
import json
import math
import os
import re
import shutil
import sys
import time
from pathlib import Path
from urllib.parse import parse_qs, urlparse

try:
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import expect, sync_playwright
except ImportError:
    sys.exit(
        "e2e.py: Playwright for Python is not installed: run `bash .ci/install-test-deps` once"
    )

# Generous: the machine may have two cores shared with a cargo build.
TIMEOUT_MS = 15_000
# The PID controller of the OpenAPI example body `TwinCreate` (api/openapi.json).
CONTROLLER = {
    "period_s": 0.01,
    "law": {
        "kind": "pid",
        "gains": [
            {"kp": 40000.0, "ki": 1000.0, "kd": 30000.0},
            {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0},
        ],
    },
}
# Its sea, for a form that asks for the waves of a regular motion.
WAVES = {
    "heave": [{"amplitude": 0.02, "angular_frequency_rad_s": 1.25, "phase_rad": 0.0}],
    "roll": [{"amplitude": 0.05, "angular_frequency_rad_s": 1.0, "phase_rad": 0.0}],
}
RUN_ID = re.compile(r"runs/([^/?#&]+)")
# The live view's budgets (step 8). Its memory is fixed-size ring buffers
# allocated when the plots are made, and each frame redraws the plots' SVG
# from scratch: between 5 s and 20 s of a 20 Hz stream the used JS heap
# after a full GC should not grow. Measured: +50 to +150 kB (V8 optimizing
# the hot code, the resource-timing entries of the 2 s polls, DevTools'
# network records for Playwright). 512 kB is far below any per-frame leak
# (900 frames, each drawing four SVG paths of kilobytes) and catches a
# per-message one of ~1.7 kB or more (300 messages; a parsed state message
# alone is ~0.75 kB in V8's heap, measured).
HEAP_GROWTH_MAX = 512_000
# Finer: the count of live plain objects and arrays (Runtime.queryObjects).
# Measured: flat within ~10 (the twin document and run list are replaced
# every 2 s, not added to); keeping each parsed message adds ~8 objects a
# message (+3500 in 15 s, tried), so 150 is well under one a message.
OBJECTS_GROWTH_MAX = 150
# The element count moves with the plots' tick count (2 elements a tick,
# 4 plots) as the data's range changes; everything else must stay put.
DOM_NODES_DRIFT_MAX = 0.05
# requestAnimationFrame runs at 60 Hz (16.7 ms) when the main thread keeps
# up; a 95th percentile under 50 ms (20 fps: three missed frames) still
# looks like a moving plot and leaves room for a two-core VM shared with a
# cargo build.
FRAME_P95_MAX_MS = 50.0
LONG_RUN_S = 30


class Failure(Exception):
    pass


def log(msg):
    print(f"[{time.monotonic() - T0:6.1f}s] {msg}", flush=True)


T0 = time.monotonic()


def check(cond, msg):
    if not cond:
        raise Failure(msg)


def samples(page, selector):
    """`data-samples` of the first element matching `selector`, as a number."""
    v = page.locator(selector).first.get_attribute("data-samples")
    check(v is not None, f"{selector} has no data-samples attribute")
    try:
        return int(float(v))
    except ValueError:
        raise Failure(f"{selector} has data-samples={v!r}, not a number")


def no_error_box(page, where):
    box = page.locator("#error")
    if box.count() and box.first.is_visible():
        text = box.first.inner_text().strip()
        check(not text, f"{where}: the error box #error shows: {text!r}")


def field(page, name):
    return page.locator(f'form#create-form [name="{name}"]')


def set_field(page, name, value):
    """Fills an input/textarea or selects an option, whichever `name` is."""
    loc = field(page, name)
    check(loc.count() > 0, f'the create form has no field name="{name}"')
    loc = loc.first
    tag = loc.evaluate("e => e.tagName.toLowerCase()")
    if tag == "select":
        loc.select_option(value)
    else:
        loc.fill(value)


def expect_field_error(page, name):
    """`.field-error[data-field=name]` with text, after the field and beside
    it (same container), and the field marked `aria-invalid="true"`."""
    err = page.locator(f'.field-error[data-field="{name}"]')
    expect(err.first, f'.field-error[data-field="{name}"] appears').to_be_visible()
    expect(err.first, f'.field-error[data-field="{name}"] has a message').not_to_have_text(
        re.compile(r"^\s*$")
    )
    expect(field(page, name).first, f'field "{name}" gets aria-invalid="true"').to_have_attribute(
        "aria-invalid", "true"
    )
    beside = field(page, name).first.evaluate(
        """(f, name) => {
            const e = document.querySelector(`.field-error[data-field="${name}"]`);
            const after = !!(f.compareDocumentPosition(e) & Node.DOCUMENT_POSITION_FOLLOWING);
            return {after, sameBox: f.parentElement.contains(e)};
        }""",
        name,
    )
    check(
        beside["after"] and beside["sameBox"],
        f'.field-error[data-field="{name}"] is not right after its field '
        f"(after the field: {beside['after']}, in the field's container: {beside['sameBox']})",
    )
    text = err.first.inner_text().strip()
    log(f'  error beside "{name}": {text!r}')


def wait_run_finished_api(page, base, run_id, timeout_s=30, want="finished"):
    deadline = time.monotonic() + timeout_s
    while True:
        r = page.request.get(f"{base}/api/v1/runs/{run_id}")
        status = r.json().get("status") if r.ok else f"HTTP {r.status}"
        if status != "running":
            check(status == want, f"run {run_id} ended {status!r}, not {want}")
            return
        check(time.monotonic() < deadline, f"run {run_id} still running after {timeout_s} s")
        time.sleep(0.2)


def run_row(page, run_id):
    """The row of the twin page's Runs table that links to `run_id`."""
    return page.locator(f'#twin-runs tbody tr:has(a[href$="/{run_id}"])')


def expect_run_listed(page, run_id, status, why, timeout=TIMEOUT_MS):
    row = run_row(page, run_id)
    expect(row, f"the twin's Runs table lists run {run_id} ({why})").to_be_visible(timeout=timeout)
    expect(row.locator(".status"), f"the Runs table row of {run_id} says {status} ({why})").to_have_text(
        re.compile(rf"^\s*{status}\s*$"), timeout=timeout
    )
    check(not page.get_by_text("No runs yet.").is_visible(), f"the Runs table says 'No runs yet.' ({why})")


def plot_window(loc):
    """(data-from, data-to) of a plot element, as numbers."""
    a, b = loc.get_attribute("data-from"), loc.get_attribute("data-to")
    check(a is not None and b is not None, "a .run-plot has no data-from/data-to")
    return float(a), float(b)


def tab_to(page, js_pred, what, max_tabs=40):
    """Presses Tab until `js_pred(document.activeElement)` holds."""
    for _ in range(max_tabs):
        page.keyboard.press("Tab")
        if page.evaluate(f"() => {{ const e = document.activeElement; return !!e && ({js_pred})(e); }}"):
            return
    raise Failure(f"{max_tabs} presses of Tab never reached {what}")


NODES_JS = """() => ({
    all: document.getElementsByTagName('*').length,
    axes: document.querySelectorAll('svg .axes .grid, svg .axes .tick').length,
})"""


def heap_and_nodes(cdp, page, tries=5):
    """The used JS heap (bytes) right after a full GC, the least of `tries`
    (the page keeps drawing between the GC and the reading: the least is the
    one with the least fresh garbage), and the DOM's element counts: all,
    and the plots' grid lines and tick labels (their number follows the
    data's range)."""
    used = []
    for _ in range(tries):
        cdp.send("HeapProfiler.collectGarbage")
        used.append(cdp.send("Runtime.getHeapUsage")["usedSize"])
        time.sleep(0.05)
    return min(used), page.evaluate(NODES_JS)


def live_objects(cdp, prototype):
    """How many objects with this prototype (a JS expression) the page's
    heap holds, after the GC `Runtime.queryObjects` makes."""
    group = "e2e-count"
    try:
        proto = cdp.send("Runtime.evaluate", {"expression": prototype, "objectGroup": group})["result"]["objectId"]
        arr = cdp.send("Runtime.queryObjects", {"prototypeObjectId": proto, "objectGroup": group})["objects"]
        got = cdp.send("Runtime.callFunctionOn", {"objectId": arr["objectId"], "returnByValue": True,
                                                  "functionDeclaration": "function () { return this.length; }"})
        return got["result"]["value"]
    finally:
        cdp.send("Runtime.releaseObjectGroup", {"objectGroup": group})


# requestAnimationFrame intervals over `ms`, and the longest task the
# Long Tasks API saw meanwhile (it reports tasks of 50 ms and more).
FRAMES_JS = """(ms) => new Promise((resolve) => {
    const gaps = [];
    let longest = 0, tasks = 0, obs = null;
    try {
        obs = new PerformanceObserver((l) => { for (const e of l.getEntries()) { tasks++; longest = Math.max(longest, e.duration); } });
        obs.observe({ type: 'longtask', buffered: false });
    } catch (e) { obs = null; }
    let last = null, end = null;
    const frame = (now) => {
        if (last === null) { last = now; end = now + ms; }
        else { gaps.push(now - last); last = now; }
        if (now < end) requestAnimationFrame(frame);
        else { if (obs) obs.disconnect(); resolve({ gaps, longest, tasks, observed: !!obs }); }
    };
    requestAnimationFrame(frame);
})"""


def run_link_id(page):
    """The run id of a#current-run, else a#last-run, or None. Read in one
    evaluation: the twin page re-renders these links on every refresh, and
    a locator found by one call may be gone by the next (which would then
    wait for it)."""
    href = page.evaluate(
        """() => {
            for (const sel of ['a#current-run', 'a#last-run']) {
                const a = document.querySelector(sel);
                if (a && a.getClientRects().length && a.getAttribute('href')) return a.getAttribute('href');
            }
            return null;
        }"""
    )
    m = RUN_ID.search(href or "")
    return m.group(1) if m else None


def test(page, base, art):
    shot = lambda name: page.screenshot(path=str(art / name), full_page=True)  # noqa: E731

    # 1. The fleet page.
    log("1. fleet page")
    page.goto(f"{base}/#/")
    expect(page.locator("table#fleet-table"), "table#fleet-table on /#/").to_be_visible()
    for sel in ("a#nav-fleet", "a#nav-create", "input#filter-vessel", "select#filter-state"):
        check(page.locator(sel).count() == 1, f"the fleet page has no {sel}")
    no_error_box(page, "fleet page")
    shot("fleet.png")

    # 2-3. Create a twin through the form, a validation error first.
    log("2. create form")
    page.locator("a#nav-create").click()
    expect(page, "a#nav-create leads to #/create").to_have_url(re.compile(r"#/create"))
    expect(page.locator("form#create-form"), "form#create-form").to_be_visible()
    check(page.locator("select#scenario-select").count() == 1, "the create form has no select#scenario-select")
    # A thesis scenario fills the form; the fields below then override it.
    scenario = "5.3.4-mr-smc-lqr-gantry-2d-still.json"
    option = page.locator(f'select#scenario-select option[value="{scenario}"]')
    expect(option, f"select#scenario-select offers {scenario}").to_have_count(1)
    page.locator("select#scenario-select").select_option(scenario)
    expect(field(page, "model.kind").first, "the scenario sets model.kind").to_have_value("gantry_2d")
    expect(field(page, "controller").first, "the scenario fills the controller").to_have_value(re.compile(r'"kind"'))
    name = f"E2E crane {int(time.time())}"
    set_field(page, "name", name)
    set_field(page, "vessel", "bad vessel/*")
    set_field(page, "model.kind", "gantry_2d")
    set_field(page, "initial_q", "0, 7, 0")
    set_field(page, "motion.kind", "regular")
    if field(page, "motion.waves").count():  # one JSON field
        set_field(page, "motion.waves", json.dumps(WAVES))
    for dof, waves in WAVES.items():  # or one field per quantity
        w = waves[0]
        for key, value in (("amplitude", w["amplitude"]),
                           ("angular_frequency_rad_s", w["angular_frequency_rad_s"]),
                           ("period_s", round(2 * math.pi / w["angular_frequency_rad_s"], 4))):
            if field(page, f"motion.waves.{dof}.{key}").count():
                set_field(page, f"motion.waves.{dof}.{key}", str(value))
    set_field(page, "controller", json.dumps(CONTROLLER, indent=2))

    log("3. a bad vessel name, then a negative payload mass")
    page.locator("button#create-submit").click()
    expect_field_error(page, "vessel")
    check("#/create" in page.url, f"a refused form left #/create for {page.url}")
    shot("create-error.png")
    set_field(page, "vessel", "mv-e2e")
    mass = field(page, "model.params.payload_mass_kg")
    if mass.count():
        good_mass = mass.first.input_value()
        mass.first.fill("-5")
        page.locator("button#create-submit").click()
        expect_field_error(page, "model.params.payload_mass_kg")
        expect(field(page, "vessel").first, "the fixed vessel field is no longer aria-invalid").not_to_have_attribute(
            "aria-invalid", "true"
        )
        mass.first.fill(good_mass)
    else:
        log("  (no model.params.payload_mass_kg field for gantry_2d; skipped)")
    shot("create.png")
    page.locator("button#create-submit").click()
    expect(page, "a created twin opens #/twins/<id>").to_have_url(re.compile(r"#/twins/[^/?#]+"))
    twin_id = re.search(r"#/twins/([^/?#]+)", page.url).group(1)
    log(f"  twin {twin_id}")

    # 4. A realtime transfer, watched live.
    log("4. twin page: a realtime transfer to y = 3")
    expect(page.locator("#twin-name"), "#twin-name shows the twin's name").to_contain_text(name)
    expect(page.locator("#twin-state"), "#twin-state of a new twin").to_have_text(re.compile(r"^\s*idle\s*$"))
    for sel in ("svg#schematic", "#plot-positions", "#plot-sway", "#plot-control", "#plot-sliding",
                "button#cancel-run", "textarea#controller-json", "button#save-controller"):
        check(page.locator(sel).count() == 1, f"the twin page has no {sel}")
    tf = page.locator("form#transfer-form")
    expect(tf, "form#transfer-form").to_be_visible()
    tf.locator('input[name="target.y"]').fill("3")
    if tf.locator('select[name="planner.kind"] option[value="smooth_step"]').count():
        tf.locator('select[name="planner.kind"]').select_option("smooth_step")
    tf.locator('input[name="planner.duration_s"]').fill("4")
    if tf.locator('input[name="settle_s"]').count():
        tf.locator('input[name="settle_s"]').fill("2")
    tf.locator('select[name="pace"]').select_option("realtime")
    page.locator("button#start-transfer").click()
    expect(page.locator("#twin-state"), "#twin-state after #start-transfer").to_have_text(
        re.compile(r"^\s*running\s*$")
    )
    # The Runs table lists the running run at once (not "No runs yet." until
    # the stored list has it or the next 2 s poll).
    expect(page.locator("a#current-run"), "a#current-run while running").to_be_visible()
    run1 = run_link_id(page)
    check(run1, "a#current-run has no runs/<id> href")
    expect_run_listed(page, run1, "running", "just started", timeout=1_500)
    expect(page.locator("#plot-positions[data-samples]"), "#plot-positions[data-samples]").to_have_count(1)
    n1 = samples(page, "#plot-positions")
    time.sleep(1.0)
    n2 = samples(page, "#plot-positions")
    log(f"  #plot-positions data-samples {n1} -> {n2} in 1 s")
    if n2 <= n1:  # one more second of grace on a loaded machine
        time.sleep(1.0)
        n2 = samples(page, "#plot-positions")
        check(n2 > n1, f"#plot-positions data-samples did not grow while running ({n1} -> {n2} in 2 s)")
    shot("twin.png")
    check(run_link_id(page) == run1, f"a#current-run no longer names run {run1}")
    log(f"  run {run1}")
    expect_run_listed(page, run1, "running", "while it runs")
    expect(page.locator("#twin-state"), "#twin-state when the transfer ends").to_have_text(
        re.compile(r"^\s*idle\s*$"), timeout=30_000
    )
    expect_run_listed(page, run1, "finished", "after it ended")
    no_error_box(page, "twin page")

    # 5. The run page.
    log("5. run page")
    link = page.locator("a#last-run")
    if not (link.count() and link.first.is_visible()):
        link = page.locator("a#current-run")
    check(link.count() and link.first.is_visible(), "neither a#last-run nor a#current-run after the run")
    link.first.click()
    expect(page, "the run link opens #/runs/<id>").to_have_url(re.compile(rf"#/runs/{re.escape(run1)}"))
    expect(page.locator("#run-status"), "#run-status").to_have_text(re.compile(r"^\s*finished\s*$"), timeout=20_000)
    expect(page.locator("table#metrics-table tr").filter(has=page.locator("td")).first,
           "table#metrics-table has rows").to_be_visible()
    rows = page.locator("table#metrics-table tr").filter(has=page.locator("td")).count()
    plots = page.locator(".run-plot[data-channel]")
    expect(plots.first, ".run-plot[data-channel]").to_be_visible()
    page.wait_for_function(
        """() => { const p = [...document.querySelectorAll('.run-plot[data-channel]')];
                   return p.length > 0 && p.every(e => Number(e.dataset.samples) > 0); }""",
        timeout=TIMEOUT_MS,
    )
    per = plots.evaluate_all("ps => ps.map(p => p.dataset.channel + '=' + p.dataset.samples)")
    log(f"  {rows} metric rows; plots {', '.join(per)}")
    for sel in ("button#zoom-reset", "input#compare-input", "button#compare-go"):
        check(page.locator(sel).count() == 1, f"the run page has no {sel}")
    shot("run.png")

    log("5b. drag-to-zoom on a run plot, then #zoom-reset")
    plot = plots.first
    full = plot_window(plot)
    box = plot.locator("svg").bounding_box()
    check(box and box["width"] > 100, f"the first .run-plot's svg has no usable box: {box}")
    y = box["y"] + box["height"] / 2
    xa, xb = box["x"] + box["width"] * 0.35, box["x"] + box["width"] * 0.65
    with page.expect_request(
        lambda r: "/trajectory" in r.url and "from=" in r.url and "to=" in r.url, timeout=TIMEOUT_MS
    ) as zreq:
        page.mouse.move(xa, y)
        page.mouse.down()
        page.mouse.move((xa + xb) / 2, y, steps=4)
        page.mouse.move(xb, y, steps=4)
        page.mouse.up()
    q = parse_qs(urlparse(zreq.value.url).query)
    zf, zt = float(q["from"][0]), float(q["to"][0])
    check(full[0] < zf < zt < full[1],
          f"the zoom request asks for {zf}..{zt} s, not inside the shown {full[0]}..{full[1]} s")
    page.wait_for_function(
        """([a, b]) => [...document.querySelectorAll('.run-plot[data-channel]')].every(
               (p) => Math.abs(Number(p.dataset.from) - a) < 1e-6 && Math.abs(Number(p.dataset.to) - b) < 1e-6)""",
        arg=[zf, zt], timeout=TIMEOUT_MS,
    )
    zoomed = plot_window(plot)
    check(zoomed[1] - zoomed[0] < 0.6 * (full[1] - full[0]),
          f"the zoomed window {zoomed} is not narrower than {full}")
    expect(page.locator("button#zoom-reset"), "#zoom-reset after a zoom").to_be_enabled()
    log(f"  window {full[0]:.3f}..{full[1]:.3f} s -> {zoomed[0]:.3f}..{zoomed[1]:.3f} s "
        f"({plot.get_attribute('data-samples')} samples drawn)")
    shot("run-zoomed.png")
    with page.expect_request(lambda r: "/trajectory" in r.url and "from=" not in r.url, timeout=TIMEOUT_MS):
        page.locator("button#zoom-reset").click()
    page.wait_for_function(
        """([a, b]) => { const p = document.querySelector('.run-plot[data-channel]');
               return Math.abs(Number(p.dataset.from) - a) < 1e-6 && Math.abs(Number(p.dataset.to) - b) < 1e-6; }""",
        arg=list(full), timeout=TIMEOUT_MS,
    )
    expect(page.locator("button#zoom-reset"), "#zoom-reset after a reset").to_be_disabled()
    log(f"  reset: {plot_window(plot)}")

    log("5c. the readout under the pointer")
    readout = plot.locator(".plot-readout")
    # The plot area spans the svg's viewBox less 64 units on the left and 22
    # on the right; the svg may be drawn narrower than its viewBox.
    vb_w = float(plot.locator("svg").get_attribute("viewBox").split()[2])
    px = box["width"] * 0.5
    t_want = full[0] + (px * vb_w / box["width"] - 64) / (vb_w - 86) * (full[1] - full[0])
    page.mouse.move(box["x"] + px, y)
    expect(readout, ".plot-readout while hovering").to_be_visible()
    text = readout.inner_text()
    m = re.match(r"t = (−?[\d.]+) s", text)
    check(m is not None, f"the readout does not start with the time: {text!r}")
    t_shown = float(m.group(1).replace("−", "-"))
    check(abs(t_shown - t_want) <= 0.01 * (full[1] - full[0]) + 0.01,
          f"the readout says t = {t_shown} s, the pointer is at {t_want:.3f} s")
    for label in plot.locator(".legend-item").all_inner_texts():
        check(label.strip() in text, f"the readout {text!r} lacks the series {label!r}")
    check(plot.locator("svg line.cursor").count() == 1, "no cursor line while hovering")
    log(f"  {text}")
    shot("run-readout.png")
    page.mouse.move(box["x"] + px, box["y"] - 40)
    expect(readout, ".plot-readout after the pointer left").to_be_hidden()
    with page.expect_download(timeout=TIMEOUT_MS) as dl:
        page.locator("a#download-csv").click()
    csv_path = art / "run1.csv"
    dl.value.save_as(str(csv_path))
    lines = csv_path.read_text().splitlines()
    check(lines and lines[0].startswith("t_s,"), f"the CSV's header is {lines[:1]!r}, not t_s,...")
    check(len(lines) > 10, f"the CSV has {len(lines)} lines, expected > 10")
    log(f"  CSV {dl.value.suggested_filename!r}: {len(lines)} lines, header {lines[0][:60]!r}")

    # 6. A second transfer back, fast, and the compare view.
    log("6. a fast transfer back to y = 0, then compare")
    page.goto(f"{base}/#/twins/{twin_id}")
    expect(page.locator("#twin-state"), "#twin-state back on the twin page").to_have_text(re.compile(r"^\s*idle\s*$"))
    tf = page.locator("form#transfer-form")
    tf.locator('input[name="target.y"]').fill("0")
    tf.locator('input[name="planner.duration_s"]').fill("4")
    tf.locator('select[name="pace"]').select_option("fast")
    page.locator("button#start-transfer").click()
    deadline = time.monotonic() + TIMEOUT_MS / 1000
    run2 = None
    while not run2 or run2 == run1:
        check(time.monotonic() < deadline, "after the second transfer no a#current-run/a#last-run names a new run")
        time.sleep(0.2)
        run2 = run_link_id(page)
    log(f"  run {run2}")
    wait_run_finished_api(page, base, run2)
    expect(page.locator("#twin-state"), "#twin-state after the fast run").to_have_text(re.compile(r"^\s*idle\s*$"))
    expect_run_listed(page, run2, "finished", "a fast run")
    expect_run_listed(page, run1, "finished", "the older run, below")
    page.goto(f"{base}/#/runs/{run2}")
    expect(page.locator("#run-status"), "#run-status of the fast run").to_have_text(re.compile(r"^\s*finished\s*$"))
    page.locator("input#compare-input").fill(run1)
    page.locator("button#compare-go").click()
    expect(page, "#compare-go leads to #/compare with both runs").to_have_url(
        re.compile(rf"#/compare\?runs={re.escape(run2)},{re.escape(run1)}$")
    )
    expect(page.locator('#compare-plot[data-runs="2"]'), '#compare-plot[data-runs="2"]').to_be_visible()
    for r in (run1, run2):
        expect(page.locator(f'.run-list a[href$="/{r}"]'), f"the compare page lists run {r}").to_have_count(1)
    check(page.locator("select#compare-channel option").count() > 0, "select#compare-channel has no options")
    no_error_box(page, "compare page")
    check(page.locator('select#compare-align option[value="clock"]').is_disabled(),
          "a fast run can be put on the service clock")
    expect(page.locator("#compare-align-note"), "#compare-align-note names the fast run").to_contain_text("realtime")
    shot("compare.png")

    # 7. The controller editor, while idle.
    log("7. controller editor: a changed gain, malformed JSON, a refused shape")
    page.goto(f"{base}/#/twins/{twin_id}")
    expect(page.locator("#twin-state"), "#twin-state on the twin page").to_have_text(re.compile(r"^\s*idle\s*$"))
    ta = page.locator("textarea#controller-json")
    save = page.locator("button#save-controller")
    msg = page.locator("#controller-msg")
    expect(ta, "textarea#controller-json shows the controller").to_have_value(re.compile(r'"gains"'))
    expect(save, "#save-controller while idle").to_be_enabled()
    ctrl = json.loads(ta.input_value())
    kp0 = ctrl["law"]["gains"][0]["kp"]
    kp1 = kp0 + 1234.5
    ctrl["law"]["gains"][0]["kp"] = kp1
    patches = []
    page.on("request", lambda r: r.method == "PATCH" and patches.append(r.url))
    ta.fill(json.dumps(ctrl, indent=2))
    save.click()
    expect(msg, "#controller-msg after saving").to_have_text(re.compile(r"Saved"))
    got = page.request.get(f"{base}/api/v1/twins/{twin_id}").json()["controller"]["law"]["gains"][0]["kp"]
    check(got == kp1, f"after #save-controller the twin's gains[0].kp is {got}, not {kp1}")
    check(len(patches) == 1, f"one save made {len(patches)} PATCH requests")
    log(f"  gains[0].kp {kp0} -> {got}")
    ta.fill('{"period_s": 0.01, "law": ')
    save.click()
    expect(msg, "#controller-msg for malformed JSON").to_have_text(re.compile(r"\S"))
    expect(msg, "#controller-msg for malformed JSON is an error").to_have_class(re.compile(r"\bbad\b"))
    expect(ta, "the malformed textarea gets aria-invalid").to_have_attribute("aria-invalid", "true")
    check(len(patches) == 1, f"malformed JSON was sent anyway ({len(patches) - 1} more PATCH requests)")
    log(f"  malformed: {msg.inner_text()!r}")
    bad = json.loads(json.dumps(ctrl))
    bad["law"]["gains"] = bad["law"]["gains"][:1]  # one gain set for two actuators
    ta.fill(json.dumps(bad, indent=2))
    with page.expect_response(lambda r: r.request.method == "PATCH") as resp:
        save.click()
    check(resp.value.status in (400, 422), f"the one-gain-set controller got HTTP {resp.value.status}, not 400/422")
    expect(msg, "#controller-msg shows the server's refusal").to_contain_text("gains")
    expect(msg, "#controller-msg for a refused controller is an error").to_have_class(re.compile(r"\bbad\b"))
    left = page.request.get(f"{base}/api/v1/twins/{twin_id}").json()["controller"]["law"]["gains"]
    check(len(left) == 2 and left[0]["kp"] == kp1, f"a refused PATCH changed the twin's gains to {left}")
    log(f"  refused (HTTP {resp.value.status}): {msg.inner_text()!r}")
    shot("controller-error.png")

    # 8. A long transfer from the keyboard only, watched for 20 s, cancelled.
    log(f"8. keyboard-only transfer of {LONG_RUN_S} s; heap, DOM and frames while live; cancel")
    page.goto(f"{base}/#/")
    page.goto(f"{base}/#/twins/{twin_id}")
    expect(page.locator("#twin-state"), "#twin-state on the twin page").to_have_text(re.compile(r"^\s*idle\s*$"))
    expect(page.locator('form#transfer-form input[name="target.y"]'), "the transfer form").to_be_visible()
    page.evaluate("() => document.activeElement && document.activeElement.blur()")
    tab_to(page, "e => e.name === 'target.y'", 'input[name="target.y"]')
    page.keyboard.press("Control+A")
    page.keyboard.type("1.5")
    tab_to(page, "e => e.name === 'planner.duration_s'", 'input[name="planner.duration_s"]')
    page.keyboard.press("Control+A")
    page.keyboard.type(str(LONG_RUN_S))
    tab_to(page, "e => e.name === 'pace'", 'select[name="pace"]')
    check(page.evaluate("() => document.activeElement.value") == "realtime", "the pace select is not realtime")
    tab_to(page, "e => e.id === 'start-transfer'", "button#start-transfer")
    focus = page.evaluate("""() => { const c = getComputedStyle(document.activeElement);
        return {outline: c.outlineStyle, width: c.outlineWidth, shadow: c.boxShadow}; }""")
    check(focus["outline"] != "none" or focus["shadow"] != "none",
          f"a focused button (#start-transfer) has no visible focus style: {focus}")
    log(f"  focused #start-transfer: outline {focus['outline']} {focus['width']}, box-shadow {focus['shadow']}")
    shot("keyboard-focus.png")
    page.keyboard.press("Enter")
    expect(page.locator("#twin-state"), "#twin-state after Enter on #start-transfer").to_have_text(
        re.compile(r"^\s*running\s*$")
    )
    t_live = time.monotonic()
    run3 = None
    while not run3 or run3 in (run1, run2):
        check(time.monotonic() - t_live < 5, "the keyboard transfer names no new run")
        time.sleep(0.1)
        run3 = run_link_id(page)
    sent = page.request.get(f"{base}/api/v1/runs/{run3}").json()
    check(sent.get("duration_s", 0) >= LONG_RUN_S,
          f"the keyboard transfer lasts {sent.get('duration_s')} s, not >= {LONG_RUN_S} s (duration not typed?)")
    expect_run_listed(page, run3, "running", "the keyboard run", timeout=3_000)
    log(f"  run {run3} ({sent['duration_s']:.1f} s planned)")

    cdp = page.context.new_cdp_session(page)
    time.sleep(max(0.0, 5.0 - (time.monotonic() - t_live)))
    n_a = samples(page, "#plot-positions")
    heap_a, nodes_a = heap_and_nodes(cdp, page)
    objs_a = [live_objects(cdp, "Object.prototype"), live_objects(cdp, "Array.prototype")]
    t_a = time.monotonic() - t_live
    fr = page.evaluate(FRAMES_JS, 3000)
    gaps = sorted(fr["gaps"])
    check(len(gaps) >= 10, f"only {len(gaps)} animation frames in 3 s")
    p95 = gaps[min(len(gaps) - 1, math.ceil(0.95 * len(gaps)) - 1)]
    median = gaps[len(gaps) // 2]
    longest = (f"{fr['longest']:.0f} ms ({fr['tasks']} long tasks)" if fr["tasks"]
               else "none >= 50 ms" if fr["observed"] else "not observable")
    log(f"  frames over 3 s: {len(gaps)}, median {median:.1f} ms, p95 {p95:.1f} ms, "
        f"max {gaps[-1]:.1f} ms; longest task: {longest}")
    check(p95 < FRAME_P95_MAX_MS, f"the 95th percentile frame interval is {p95:.1f} ms, not < {FRAME_P95_MAX_MS} ms")
    time.sleep(max(0.0, 20.0 - (time.monotonic() - t_live)))
    check(page.locator("#twin-state").inner_text().strip() == "running", "the long run ended before 20 s")
    n_b = samples(page, "#plot-positions")
    heap_b, nodes_b = heap_and_nodes(cdp, page)
    objs_b = [live_objects(cdp, "Object.prototype"), live_objects(cdp, "Array.prototype")]
    t_b = time.monotonic() - t_live
    cdp.detach()
    growth = heap_b - heap_a
    drift = (nodes_b["all"] - nodes_a["all"]) / nodes_a["all"]
    rest_a, rest_b = nodes_a["all"] - nodes_a["axes"], nodes_b["all"] - nodes_b["axes"]
    log(f"  at {t_a:.1f} s: heap {heap_a / 1e6:.3f} MB, {nodes_a['all']} elements ({nodes_a['axes']} ticks/grid), "
        f"{n_a} samples drawn; at {t_b:.1f} s: heap {heap_b / 1e6:.3f} MB, {nodes_b['all']} elements "
        f"({nodes_b['axes']} ticks/grid), {n_b} samples drawn")
    log(f"  heap growth {growth / 1e3:+.1f} kB (max {HEAP_GROWTH_MAX / 1e3:.0f} kB), "
        f"elements {drift * 100:+.2f} % (max ±{DOM_NODES_DRIFT_MAX * 100:.0f} %), "
        f"without ticks/grid {rest_a} -> {rest_b}")
    log(f"  live plain objects {objs_a[0]} -> {objs_b[0]}, arrays {objs_a[1]} -> {objs_b[1]} "
        f"(max +{OBJECTS_GROWTH_MAX} each)")
    check(n_b > n_a, f"#plot-positions did not grow while live ({n_a} -> {n_b} samples)")
    if growth >= HEAP_GROWTH_MAX:
        # Over budget once: a leak grows again in the next window, a
        # one-time allocation (V8 tiering up the drawing code on a loaded
        # machine; seen once at +703 kB with the object counts flat) does
        # not. Watch 8 s more against the budget scaled to 8 s.
        cdp = page.context.new_cdp_session(page)
        time.sleep(max(0.0, 28.0 - (time.monotonic() - t_live)))
        check(page.locator("#twin-state").inner_text().strip() == "running", "the long run ended before 28 s")
        heap_c, _ = heap_and_nodes(cdp, page)
        t_c = time.monotonic() - t_live
        cdp.detach()
        budget = HEAP_GROWTH_MAX * (t_c - t_b) / (t_b - t_a)
        log(f"  heap over budget once; then {(heap_c - heap_b) / 1e3:+.1f} kB in {t_c - t_b:.1f} s "
            f"(max {budget / 1e3:.0f} kB)")
        check(heap_c - heap_b < budget,
              f"the live view's JS heap grew {growth / 1e3:.0f} kB in {t_b - t_a:.0f} s (max {HEAP_GROWTH_MAX / 1e3:.0f} kB), "
              f"then {(heap_c - heap_b) / 1e3:.0f} kB in {t_c - t_b:.0f} s (max {budget / 1e3:.0f} kB)")
    for kind, a, b in (("plain objects", objs_a[0], objs_b[0]), ("arrays", objs_a[1], objs_b[1])):
        check(b - a < OBJECTS_GROWTH_MAX,
              f"the live view holds {b - a} more {kind} after {t_b - t_a:.0f} s ({a} -> {b}; max +{OBJECTS_GROWTH_MAX})")
    check(abs(drift) <= DOM_NODES_DRIFT_MAX,
          f"the live view's element count went {nodes_a['all']} -> {nodes_b['all']} ({drift * 100:+.1f} %)")
    check(rest_a == rest_b,
          f"the live view's elements other than ticks and grid lines went {rest_a} -> {rest_b}")
    shot("twin-live.png")
    expect(page.locator("button#cancel-run"), "#cancel-run while running").to_be_enabled()
    expect(page.locator("button#delete-twin"), "#delete-twin while running").to_be_disabled()
    page.locator("button#cancel-run").click()
    expect(page.locator("#twin-state"), "#twin-state after #cancel-run").to_have_text(
        re.compile(r"^\s*idle\s*$")
    )
    wait_run_finished_api(page, base, run3, timeout_s=10, want="cancelled")
    expect_run_listed(page, run3, "cancelled", "a cancelled run")
    expect(page.locator("button#cancel-run"), "#cancel-run once idle").to_be_disabled()
    no_error_box(page, "twin page after cancel")

    # Two realtime runs on the service clock: the later one starts where it
    # started, so the shared axis reaches past both runs' own lengths.
    log("8b. compare the first and the cancelled run on the service clock")
    page.goto(f"{base}/#/compare?runs={run1},{run3}")
    expect(page.locator('#compare-plot[data-runs="2"]'), '#compare-plot[data-runs="2"]').to_be_visible()
    cplot = page.locator(".compare-channel-plot").first
    expect(cplot, "a compare plot with samples").to_have_attribute("data-samples", re.compile(r"^[1-9]"))
    own = plot_window(cplot)
    epochs = [page.request.get(f"{base}/api/v1/runs/{r}").json()["epoch_unix_s"] for r in (run1, run3)]
    gap = epochs[1] - epochs[0]
    check(gap > 0, f"the cancelled run started {gap} s after the first")
    page.locator("select#compare-align").select_option("clock")
    expect(page.locator('#compare-plot[data-align="clock"]'), "#compare-plot on the service clock").to_have_count(1)
    page.wait_for_function(
        "(to) => { const p = document.querySelector('.compare-channel-plot');"
        " return p && Number(p.dataset.to) > to; }", arg=own[1] + 0.5 * gap, timeout=TIMEOUT_MS)
    clock = plot_window(page.locator(".compare-channel-plot").first)
    check(abs(clock[0] - own[0]) < 1e-6, f"on the service clock the axis starts at {clock[0]}, not {own[0]}")
    log(f"  axis {own[0]:.2f}..{own[1]:.2f} s from each start, {clock[0]:.2f}..{clock[1]:.2f} s "
        f"on the service clock (starts {gap:.2f} s apart)")
    shot("compare-clock.png")

    # The fleet lists the twin, idle, and filters by vessel and state.
    log("9. fleet row, vessel and state filters")
    page.locator("a#nav-fleet").click()
    row = page.locator(f'table#fleet-table tr[data-twin-id="{twin_id}"]')
    expect(row, "the fleet lists the new twin").to_be_visible()
    expect(row.locator("td.state"), "its td.state").to_have_text(re.compile(r"^\s*idle\s*$"))
    check(row.locator("td.sway").count() == 1 and row.locator("a.twin-link").count() == 1,
          "the fleet row has no td.sway or a.twin-link")
    page.locator("input#filter-vessel").fill("no-such-vessel")
    expect(row, "input#filter-vessel hides a twin of another vessel").to_be_hidden()
    page.locator("input#filter-vessel").fill("mv-e2e")
    expect(row, "input#filter-vessel shows a twin of its vessel").to_be_visible()
    state = page.locator("select#filter-state")
    state.select_option("running")
    expect(row, 'select#filter-state "running" hides an idle twin').to_be_hidden()
    state.select_option("faulted")
    expect(row, 'select#filter-state "faulted" hides an idle twin').to_be_hidden()
    state.select_option("idle")
    expect(row, 'select#filter-state "idle" shows it').to_be_visible()
    expect(row.locator("td.state"), "its td.state under the idle filter").to_have_text(re.compile(r"^\s*idle\s*$"))
    state.select_option("")
    expect(row, 'select#filter-state "any state" shows it').to_be_visible()

    log("10. a twin on a live REST feed from a TSS1 sensor, through the form")
    page.locator("a#nav-create").click()
    page.locator("select#scenario-select").select_option("5.3.4-mr-smc-lqr-gantry-2d-still.json")
    set_field(page, "name", "E2E MRU crane")
    set_field(page, "vessel", "mv-e2e-mru")
    set_field(page, "initial_q", "0, 7, 0")
    set_field(page, "motion.kind", "rest")
    live = page.locator('form#create-form [data-motion="rest"]')
    live.locator('[name="motion.sensor.format"]').select_option("tss1")
    arm = live.locator('[name="motion.sensor.lever_arm_m"]')
    arm.fill("1, -8")
    page.locator("button#create-submit").click()
    expect(page.locator('.field-error[data-field="motion.sensor.lever_arm_m"]').first,
           "a two-number lever arm is refused beside its field").not_to_have_text("")
    arm.fill("1, -8, 3")
    page.locator("button#create-submit").click()
    expect(page, "the MRU twin opens #/twins/<id>").to_have_url(re.compile(r"#/twins/[^/?#]+"))
    mru_id = re.search(r"#/twins/([^/?#]+)", page.url).group(1)
    doc = page.request.get(f"{base}/api/v1/twins/{mru_id}").json()
    sensor = doc["motion"].get("sensor", {})
    check(doc["motion"]["kind"] == "rest" and sensor.get("format") == "tss1" and sensor.get("lever_arm_m") == [1, -8, 3],
          f"the form's sensor did not reach the twin: {doc['motion']}")
    log(f"  twin {mru_id}: motion {json.dumps(doc['motion'])}")
    # The twin names no estimator: its page says which one its format takes.
    expect(page.locator("dd#rate-estimator"), "the MRU twin's estimator").to_have_text(
        "Savitzky-Golay order 3 over 0.5 s")

    # An ended run goes from its page, back to its twin, whose Runs table no
    # longer lists it; the other runs keep their samples.
    log("11. delete the cancelled run, then the MRU twin")
    page.goto(f"{base}/#/runs/{run3}")
    delete_run = page.locator("button#delete-this-run")
    expect(delete_run, "#delete-this-run on an ended run").to_be_visible()
    page.once("dialog", lambda d: d.dismiss())
    delete_run.click()
    expect(delete_run, "#delete-this-run after a dismissed confirmation").to_be_enabled()
    check(page.request.get(f"{base}/api/v1/runs/{run3}").status == 200,
          "a dismissed confirmation deleted the run")
    page.once("dialog", lambda d: d.accept())
    delete_run.click()
    expect(page, "a deleted run's page goes to its twin").to_have_url(re.compile(rf"#/twins/{re.escape(twin_id)}$"))
    check(page.request.get(f"{base}/api/v1/runs/{run3}").status == 404, f"run {run3} is still there")
    expect_run_listed(page, run1, "finished", "the twin's other run after a delete")
    expect(run_row(page, run3), "the deleted run's row").to_have_count(0)
    check(page.request.get(f"{base}/api/v1/runs/{run1}/trajectory?max_points=2").status == 200,
          f"run {run1} lost its samples")
    no_error_box(page, "twin page after a run's delete")

    # A twin goes from its page to the fleet, which no longer lists it.
    page.goto(f"{base}/#/twins/{mru_id}")
    delete_twin = page.locator("button#delete-twin")
    expect(delete_twin, "#delete-twin on an idle twin").to_be_enabled()
    page.once("dialog", lambda d: d.accept())
    delete_twin.click()
    expect(page, "a deleted twin's page goes to the fleet").to_have_url(re.compile(r"#/$"))
    check(page.request.get(f"{base}/api/v1/twins/{mru_id}").status == 404, f"twin {mru_id} is still there")
    expect(page.locator(f'table#fleet-table tr[data-twin-id="{twin_id}"]'), "the fleet lists the other twin").to_be_visible()
    expect(page.locator(f'table#fleet-table tr[data-twin-id="{mru_id}"]'), "the deleted twin's fleet row").to_have_count(0)
    no_error_box(page, "fleet after a twin's delete")

    # A deleted twin's run stays, naming its twin without a link (a twin
    # created since under the id would be another twin).
    examples = page.request.get(f"{base}/api/v1/openapi.json").json()["components"]["schemas"]
    created = page.request.post(f"{base}/api/v1/twins", data={**examples["TwinCreate"]["example"], "name": "short-lived"})
    check(created.status == 201, f"POST /twins: HTTP {created.status} {created.text()}")
    gone_id = created.json()["id"]
    started = page.request.post(f"{base}/api/v1/twins/{gone_id}/transfers", data=examples["TransferRequest"]["example"])
    check(started.status == 202, f"POST transfers: HTTP {started.status} {started.text()}")
    gone_run = started.json()["run_id"]
    wait_run_finished_api(page, base, gone_run)
    check(page.request.delete(f"{base}/api/v1/twins/{gone_id}").status == 204, f"twin {gone_id} was not deleted")

    # Every run, across twins, with its filters.
    log("12. the runs page and its filters")
    page.locator("a#nav-runs").click()
    expect(page, "a#nav-runs opens #/runs").to_have_url(re.compile(r"#/runs$"))
    listed = page.locator(f'table#runs-table tr[data-run-id="{run1}"]')
    expect(listed, "the runs page lists the first run").to_be_visible()
    expect(listed.locator("td.status"), "its td.status").to_have_text(re.compile(r"^\s*finished\s*$"))
    expect(listed.locator(f'td.twin a[href="#/twins/{twin_id}"]'), "its twin link").to_have_count(1)
    expect(page.locator(f'table#runs-table tr[data-run-id="{run3}"]'), "the deleted run's row").to_have_count(0)
    orphan = page.locator(f'table#runs-table tr[data-run-id="{gone_run}"] td.twin')
    expect(orphan, "a deleted twin's run names its twin").to_have_text(re.compile(r"\(deleted\)\s*$"))
    expect(orphan.locator("a"), "a deleted twin's run links to no twin").to_have_count(0)
    page.locator("select#runs-status").select_option("interrupted")
    expect(listed, 'select#runs-status "interrupted" hides a finished run').to_be_hidden()
    expect(page.get_by_text("No runs match."), "the empty note").to_be_visible()
    page.locator("select#runs-status").select_option("finished")
    expect(listed, 'select#runs-status "finished" shows it').to_be_visible()
    page.locator("select#runs-kind").select_option("simulation")
    expect(listed, 'select#runs-kind "simulation" hides a transfer').to_be_hidden()
    page.locator("select#runs-kind").select_option("transfer")
    expect(listed, 'select#runs-kind "transfer" shows it').to_be_visible()
    # A refresh (every 3 s) keeps the rows, so a focused link stays focused.
    listed.locator("a.run-link").focus()
    page.wait_for_timeout(3500)
    check(listed.locator("a.run-link").evaluate("(a) => a === document.activeElement"),
          "a refresh of the runs page took the focus from a run's link")
    listed.locator("a.run-link").click()
    expect(page, "a run's link opens its page").to_have_url(re.compile(rf"#/runs/{re.escape(run1)}$"))
    no_error_box(page, "runs page")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the service, e.g. http://127.0.0.1:8080")
    ap.add_argument("--artifacts", required=True, help="folder for screenshots and the CSV")
    ap.add_argument("--chromium", default=os.environ.get("CHROMIUM") or shutil.which("chromium"),
                    help="the browser (default: chromium on PATH)")
    ap.add_argument("--headed", action="store_true")
    a = ap.parse_args()
    if not a.chromium:
        sys.exit("e2e.py: no chromium on PATH: run `bash .ci/install-test-deps` once")
    base = a.base.rstrip("/")
    art = Path(a.artifacts)
    art.mkdir(parents=True, exist_ok=True)

    console = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=a.chromium, headless=not a.headed,
                                    args=["--no-sandbox"])
        ctx = browser.new_context(viewport={"width": 1280, "height": 900}, accept_downloads=True)
        page = ctx.new_page()
        page.set_default_timeout(TIMEOUT_MS)
        expect.set_options(timeout=TIMEOUT_MS)
        page.on("console", lambda m: m.type in ("error", "warning")
                and console.append(f"console.{m.type}: {m.text}"))
        page.on("response", lambda r: r.status >= 400 and not r.url.endswith("/favicon.ico")
                and console.append(f"HTTP {r.status}: {r.request.method} {r.url}"))
        page.on("pageerror", lambda e: console.append(f"uncaught exception: {e}"))
        page.on("requestfailed", lambda r: console.append(f"request failed: {r.method} {r.url} ({r.failure})"))
        ok = False
        try:
            test(page, base, art)
            errors = [c for c in console if c.startswith("uncaught exception")]
            check(not errors, "the page threw: " + "; ".join(errors))
            ok = True
        except (Failure, AssertionError, PlaywrightError) as e:
            print(f"\nFAILED: {str(e).strip()}", file=sys.stderr)
            print(f"at {page.url}", file=sys.stderr)
            try:
                page.screenshot(path=str(art / "failure.png"), full_page=True)
                print(f"screenshot: {art / 'failure.png'}", file=sys.stderr)
            except PlaywrightError:
                pass
        finally:
            if console and not ok:
                print("browser console:\n  " + "\n  ".join(console[-40:]), file=sys.stderr)
            browser.close()
    if not ok:
        sys.exit(1)
    log(f"PASSED; screenshots in {art}")


if __name__ == "__main__":
    main()
