"""The web page in a real browser: Debian's Chromium, headless, driven by
chromium-driver through python3-selenium, against a real tcpcal-server
(--http) whose tool library is filled through the CLI, as a cell would.

Checks that the fleet view lists the saved tools with the drifted one
marked, that a tool's view draws its history plot and residuals, that a new
save appears without a reload, that a deletion shows as such, and that an
unreachable server says so; measures the first paint of a 1,000-tool fleet
(reported, not asserted). Every wait is for a condition, never a fixed
sleep. Screenshots of both views go to --screenshots (docs/ has the
committed ones: `--screenshots docs`).

usage: web_browser_test.py --server BINARY --cli BINARY --datasets DIR
                           [--screenshots DIR] [--fleet-size N]
                           [--only PageTest|TokenTest|FleetSpeedTest]
Exit 77 (ctest: skipped) when Chromium, its driver or selenium is missing.
"""

import argparse
import csv
import io
import json
import math
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None
SKIP = 77

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
# How often the page polls in these tests (its default is 3 s).
POLL_MS = 300
# The longest wait for any condition: generous for a loaded 2-core machine.
WAIT_S = 30


def read_log(path):
    """(comment lines, header, rows) of an approach-log CSV."""
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    body = [line for line in lines if line and not line.startswith("#")]
    rows = list(csv.DictReader(body))
    return comments, list(rows[0].keys()), rows


def write_log(path, comments, header, rows):
    with open(path, "w", newline="") as f:
        for line in comments:
            f.write(line + "\n")
        writer = csv.DictWriter(f, fieldnames=header, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def moved(rows, delta_mm, scale=1.0):
    """Rows whose poses put the TCP delta_mm further along the flange's x
    axis: p' = p - R (delta, 0, 0), R from the quaternion columns. scale is
    the file's length unit in mm (1000 for a log in metres)."""
    out = []
    for row in rows:
        w, x, y, z = (float(row[k]) for k in ("qw", "qx", "qy", "qz"))
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        column = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z),
                  2 * (x * z - w * y))
        row = dict(row)
        for key, r in zip(("x", "y", "z"), column):
            row[key] = "%.6f" % (float(row[key]) - r * delta_mm / scale)
        out.append(row)
    return out


class Server:
    """tcpcal-server with gRPC and HTTP on ephemeral loopback ports."""

    def __init__(self, folder, name, *flags):
        self.folder = folder
        self.log = open(os.path.join(folder, name + ".log"), "a")
        self.process = subprocess.Popen(
            [ARGS.server, "--listen=127.0.0.1:0", "--http=127.0.0.1:0",
             "--db=" + os.path.join(folder, name + ".db")] + list(flags),
            stdout=subprocess.PIPE, stderr=self.log, text=True)
        line = self.process.stdout.readline()
        # "tcpcal-server listening on HOST:PORT, http://HOST:PORT/"
        if "listening on " not in line or ", http" not in line:
            self.process.kill()
            raise RuntimeError("tcpcal-server did not start: %r" % line)
        grpc, self.url = line.strip().split("listening on ")[1].split(", ")
        self.address = grpc

    def cli(self, *args):
        """tcpcal ... --server ADDRESS in the server's folder (logs are
        named relative to it, as their records' source); its output, or an
        error with it."""
        command = [ARGS.cli] + list(args) + ["--server", self.address]
        done = subprocess.run(command, capture_output=True, text=True,
                              timeout=300, cwd=self.folder)
        if done.returncode != 0:
            raise RuntimeError("%s: exit %d\n%s%s" % (
                " ".join(command), done.returncode, done.stdout, done.stderr))
        return done.stdout

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()


def start_browser(folder):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    # As this machine requires: headless, no sandbox (root in a container),
    # and none of Chromium's own network traffic (its closed network
    # refuses those connections, which stalls the browser).
    for flag in ("--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-quic", "--no-first-run",
                 "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", "--window-size=1400,1000",
                 "--user-data-dir=" + tempfile.mkdtemp(
                     prefix="chromium-", dir=folder)):
        options.add_argument(flag)
    service = Service(executable_path=CHROMEDRIVER,
                      log_path=os.path.join(folder, "chromedriver.log"))
    driver = webdriver.Chrome(service=service, options=options)
    driver.set_page_load_timeout(WAIT_S)
    driver.set_script_timeout(WAIT_S)
    return driver


def wait_for(driver, condition, what):
    from selenium.webdriver.support.ui import WebDriverWait
    from selenium.common.exceptions import TimeoutException
    try:
        return WebDriverWait(driver, WAIT_S, poll_frequency=0.1).until(
            lambda d: condition(d))
    except TimeoutException:
        raise AssertionError("waited %d s for %s; the page shows:\n%s" % (
            WAIT_S, what, driver.find_element("tag name", "body").text[:2000]))


def screenshot(driver, name):
    """The whole page (its full height) into --screenshots."""
    height = driver.execute_script(
        "return document.documentElement.scrollHeight")
    driver.set_window_size(1400, min(4000, height + 20))
    driver.save_screenshot(os.path.join(ARGS.screenshots, name))
    driver.set_window_size(1400, 1000)


def rows(driver):
    """The fleet table's rows: (robot, tool) -> class names."""
    return {(r["robot"], r["tool"]): r["cls"] for r in driver.execute_script(
        "return [...document.querySelectorAll('#fleet-rows tr[data-robot]')]"
        ".map(r => ({robot: r.dataset.robot, tool: r.dataset.tool,"
        " cls: r.className}))")}


class PageTest(unittest.TestCase):
    """One server and one browser for the ordered steps below."""

    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.mkdtemp(prefix="tcpcal_web_test_")
        cls.server = Server(cls.folder, "fleet")
        try:
            cls.fill_library()
            cls.driver = start_browser(cls.folder)
        except BaseException:
            # tearDownClass does not run after a failed setUpClass.
            cls.server.stop()
            shutil.rmtree(cls.folder, ignore_errors=True)
            raise
        # Pages of 2 records: the page follows next_page_token.
        cls.page = cls.server.url + "?poll_ms=%d&page_size=2" % POLL_MS

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()
        cls.server.stop()
        shutil.rmtree(cls.folder, ignore_errors=True)

    @classmethod
    def log_file(cls, name, comments, header, rows_):
        """A log written into the folder, by its name there."""
        write_log(os.path.join(cls.folder, name + ".csv"), comments, header,
                  rows_)
        return name + ".csv"

    @classmethod
    def dataset(cls, name):
        """A dataset copied into the folder, by its name there."""
        shutil.copy(os.path.join(ARGS.datasets, name), cls.folder)
        return name

    @classmethod
    def fill_library(cls):
        d = ARGS.datasets
        s = cls.server
        # A few cells of the bundled fleet, one save for all.
        comments, header, fleet = read_log(os.path.join(d, "fleet.csv"))
        cells = [r for r in fleet if r["robot"] in
                 ("cell000", "cell001", "cell002", "cell003")]
        cls.cells = {(r["robot"], r["tool"]) for r in cells}
        s.cli("solve", "--save", "--note", "commissioning",
              cls.log_file("cells", comments, header, cells))
        s.cli("solve", "--save", "--note", "commissioning",
              cls.dataset("four_point.csv"))
        s.cli("solve", "--save", cls.dataset("twelve_noisy.csv"))
        s.cli("solve", "--save", cls.dataset("repetitions.csv"))
        # r2/spindle three times: its outliers every time, the third save
        # moved 1.5 mm (over the 1 mm limit: a bent spindle).
        comments, header, spindle = read_log(
            os.path.join(d, "outliers_15pct.csv"))
        s.cli("solve", "--save", "--note", "new spindle",
              cls.dataset("outliers_15pct.csv"))
        s.cli("solve", "--save", "--note", "weekly check",
              cls.log_file("spindle2", comments, header, moved(spindle, 0.02)))
        s.cli("solve", "--save", "--note", "after the crash in cell 2",
              cls.log_file("spindle3", comments, header, moved(spindle, 1.5)))
        # r3/glue deleted: its history stays, shown as a deletion.
        s.cli("tools", "delete", "r3", "glue", "--note", "glue cell retired")

    def test_1_fleet_lists_the_tools_with_the_drifted_one_marked(self):
        d = self.driver
        d.get(self.page)
        wait_for(d, lambda d: ("r2", "spindle") in rows(d), "the fleet table")
        found = rows(d)
        expected = self.cells | {("r1", "gripper"), ("r1", "torch"),
                                 ("r2", "spindle")}
        self.assertEqual(set(found), expected,
                         "every saved tool, the deleted r3/glue left out")
        self.assertIn("over", found[("r2", "spindle")].split())
        for key in expected - {("r2", "spindle")}:
            self.assertNotIn("over", found[key].split(), key)
        spindle = d.find_element(
            "css selector", 'tr[data-robot="r2"][data-tool="spindle"]')
        self.assertIn("drift over limit", spindle.text)
        self.assertIn("outliers", spindle.text)
        summary = d.find_element("id", "fleet-summary").text
        self.assertIn("1 drifted over the limit", summary)
        # Every row shown: no "Show more".
        self.assertFalse(d.find_element("id", "more").is_displayed())
        # Filtering by robot, then sorting by RMS, descending.
        box = d.find_element("id", "filter-robot")
        box.send_keys("r1")
        wait_for(d, lambda d: set(rows(d)) == {("r1", "gripper"),
                                               ("r1", "torch")},
                 "the robot filter")
        self.assertIn("robot=r1", d.current_url)
        from selenium.webdriver.common.keys import Keys
        box.send_keys(Keys.BACKSPACE, Keys.BACKSPACE)
        wait_for(d, lambda d: len(rows(d)) == len(expected), "no filter")
        rms = d.find_element("css selector", 'th[data-key="rms"] button')
        rms.click()
        rms.click()
        wait_for(d, lambda d: d.find_element(
            "css selector", 'th[data-key="rms"]').get_attribute(
                "aria-sort") == "descending", "the sort")
        values = d.execute_script(
            "return [...document.querySelectorAll('#fleet-rows tr')]"
            ".map(r => Number(r.children[9].textContent))")
        self.assertEqual(values, sorted(values, reverse=True))
        # The sort is part of the address, for a ticket.
        self.assertIn("sort=rms", d.current_url)
        screenshot(d, "web-fleet.png")
        # The summary's count of drifted tools is a button: the table keeps
        # only the tools that need attention, and the address says so.
        d.find_element("css selector",
                       "#fleet-summary button.attention.bad").click()
        wait_for(d, lambda d: "attention=1" in d.current_url,
                 "the attention filter")
        shown = rows(d)
        self.assertIn(("r2", "spindle"), shown)
        self.assertLess(len(shown), len(expected))
        self.assertTrue(d.find_element("id", "filter-attention").is_selected())

    def test_2_a_tool_draws_its_history_and_residuals(self):
        d = self.driver
        d.get(self.server.url +
              "?poll_ms=%d&page_size=2#/tools/r2/spindle" % POLL_MS)
        wait_for(d, lambda d: len(d.find_elements(
            "css selector", "#tcp-plot svg")) == 3, "the TCP plots")
        for axis in "xyz":
            plot = d.find_element("css selector",
                                  '#tcp-plot svg[data-axis="%s"]' % axis)
            self.assertEqual(
                len(plot.find_elements("css selector", "circle.point")), 3)
            self.assertEqual(
                len(plot.find_elements("css selector", "polygon.band")), 1,
                "the ±2σ band")
            self.assertEqual(
                len(plot.find_elements("css selector", "circle.over")), 1,
                "the revision over the drift limit")
        bars = d.find_elements("css selector", "#residual-plot rect.residual")
        outliers = d.find_elements("css selector",
                                   "#residual-plot rect.outlier")
        self.assertEqual(len(bars), 40, "one bar per pose of the log")
        history = json.loads(d.execute_script(
            "return fetch('/api/v1/tools/r2/spindle/history')"
            ".then(r => r.text())"))
        latest = history["records"][-1]
        self.assertEqual(len(outliers),
                         latest["pose_count"] - latest["inlier_count"])
        self.assertGreater(len(outliers), 0)
        drift = d.find_element("id", "drift-table").text
        self.assertIn("over limit", drift)
        revisions = d.find_element("id", "revisions").text
        self.assertIn("after the crash in cell 2", revisions)
        self.assertIn(latest["request_id"], revisions)
        screenshot(d, "web-tool.png")
        # A deletion shows as such.
        d.get(self.server.url + "?poll_ms=%d#/tools/r3/glue" % POLL_MS)
        banner = wait_for(d, lambda d: d.find_elements(
            "id", "deleted-banner"), "the deletion banner")[0]
        self.assertIn("glue cell retired", banner.text)
        self.assertEqual(len(d.find_elements(
            "css selector", "#revisions tr.deleted")), 1)
        self.assertEqual(len(d.find_elements(
            "css selector", "#tcp-plot line.deletion")), 3)
        # An unknown tool says so.
        d.get(self.server.url + "?poll_ms=%d#/tools/r9/none" % POLL_MS)
        wait_for(d, lambda d: "no tool 'none' on robot 'r9'" in
                 d.find_element("id", "view").text, "the not-found message")

    def test_3_a_new_save_appears_without_a_reload(self):
        d = self.driver
        d.get(self.page)
        wait_for(d, lambda d: ("r2", "spindle") in rows(d), "the fleet")
        d.execute_script("window.notReloaded = true")
        self.server.cli("solve", "--save", self.dataset("metres.csv"))
        wait_for(d, lambda d: ("r8", "cutter") in rows(d),
                 "the new tool r8/cutter")
        self.assertTrue(d.execute_script("return window.notReloaded === true"))
        # And in a tool's view: a new revision of r1/gripper.
        d.find_element("css selector",
                       'tr[data-robot="r1"][data-tool="gripper"] a').click()
        wait_for(d, lambda d: len(d.find_elements(
            "css selector", "#revisions tbody tr")) == 1, "one revision")
        comments, header, gripper = read_log(
            os.path.join(ARGS.datasets, "four_point.csv"))
        self.server.cli("solve", "--save", "--note", "re-taught", self.log_file(
            "gripper2", comments, header, moved(gripper, 0.1)))
        wait_for(d, lambda d: len(d.find_elements(
            "css selector", "#revisions tbody tr")) == 2, "the new revision")
        self.assertIn("re-taught", d.find_element("id", "revisions").text)
        self.assertTrue(d.execute_script("return window.notReloaded === true"))

    def test_4_an_unreachable_server_says_so(self):
        d = self.driver
        d.get(self.page)
        wait_for(d, lambda d: ("r2", "spindle") in rows(d), "the fleet")
        self.assertFalse(d.find_element("id", "unreachable").is_displayed())
        self.server.stop()
        banner = wait_for(d, lambda d: d.find_element("id", "unreachable")
                          if d.find_element("id", "unreachable").is_displayed()
                          else None, "the unreachable banner")
        self.assertIn("unreachable", banner.text)
        self.assertIn(d.execute_script("return location.host"), banner.text)
        # What was shown stays, marked stale.
        self.assertIn("stale", d.find_element("id", "view").get_attribute(
            "class"))
        self.assertIn(("r2", "spindle"), rows(d))


class TokenTest(unittest.TestCase):
    """With --auth_tokens the page asks for a reader token once, and keeps
    it for the tab."""

    def test_the_page_asks_for_a_token_and_keeps_it(self):
        folder = tempfile.mkdtemp(prefix="tcpcal_web_token_")
        server = None
        driver = None
        try:
            tokens = os.path.join(folder, "tokens")
            with open(tokens, "w") as f:
                f.write("reader-token-0123456789 reader fleet viewer\n")
            os.chmod(tokens, 0o600)
            # Saved first without tokens, then served with them.
            server = Server(folder, "guarded")
            shutil.copy(os.path.join(ARGS.datasets, "four_point.csv"), folder)
            server.cli("solve", "--save", "four_point.csv")
            server.stop()
            server = Server(folder, "guarded", "--auth_tokens=" + tokens)
            driver = start_browser(folder)
            driver.get(server.url + "?poll_ms=%d" % POLL_MS)
            form = wait_for(driver, lambda d: d.find_element("id", "token-form")
                            if d.find_element("id", "token-form").is_displayed()
                            else None, "the token prompt")
            self.assertIn("role reader", form.text)
            self.assertEqual(rows(driver), {})
            # An unknown token: asked again, saying why.
            box = driver.find_element("id", "token-input")
            box.send_keys("not-a-token-of-ours-at-all")
            driver.find_element("css selector",
                                "#token-form button[type=submit]").click()
            wait_for(driver, lambda d: d.find_element("id", "token-form")
                     .is_displayed() and "not one this server knows" in
                     d.find_element("id", "token-why").text,
                     "the prompt again, for an unknown token")
            box.send_keys("reader-token-0123456789")
            driver.find_element("css selector",
                                "#token-form button[type=submit]").click()
            wait_for(driver, lambda d: ("r1", "gripper") in rows(d),
                     "the fleet, with the reader token")
            self.assertFalse(
                driver.find_element("id", "token-form").is_displayed())
            # Kept for the tab: a reload asks no more.
            driver.refresh()
            wait_for(driver, lambda d: ("r1", "gripper") in rows(d),
                     "the fleet after a reload")
            self.assertFalse(
                driver.find_element("id", "token-form").is_displayed())
        finally:
            if driver:
                driver.quit()
            if server:
                server.stop()
            shutil.rmtree(folder, ignore_errors=True)


class FleetSpeedTest(unittest.TestCase):
    """The first paint of a 1,000-tool fleet, measured in the browser and
    reported (not asserted: timings go to reports, not pass/fail)."""

    def test_first_paint_of_a_large_fleet(self):
        folder = tempfile.mkdtemp(prefix="tcpcal_web_speed_")
        server = Server(folder, "big")
        driver = None
        try:
            comments, header, fleet = read_log(
                os.path.join(ARGS.datasets, "fleet.csv"))
            problems = {}
            for row in fleet:
                problems.setdefault((row["robot"], row["tool"]), []).append(row)
            poses = list(problems.values())
            tools = ("weld", "grip", "glue", "probe", "spindle")
            big = []
            for k in range(ARGS.fleet_size):
                for row in poses[k % len(poses)]:
                    row = dict(row)
                    row["robot"] = "robot%04d" % (k // len(tools))
                    row["tool"] = tools[k % len(tools)]
                    big.append(row)
            path = os.path.join(folder, "big.csv")
            write_log(path, comments, header, big)
            server.cli("solve", "--save", path)
            driver = start_browser(folder)
            url = server.url + "?poll_ms=60000"
            # One load first, unmeasured: a new browser profile's first page
            # also loads the fonts, which no later page does.
            driver.get(url)
            wait_for(driver, lambda d: d.execute_script(
                "return window.tcpcalFleetDrawn || null"), "the first load")
            runs = []
            for _ in range(3):
                driver.get("about:blank")
                driver.get(url)
                drawn = wait_for(
                    driver, lambda d: d.execute_script(
                        "return window.tcpcalFleetDrawn || null"),
                    "the %d-tool table" % ARGS.fleet_size)
                first_rows = min(200, ARGS.fleet_size)
                self.assertEqual(drawn["rows"], first_rows)
                self.assertEqual(len(rows(driver)), first_rows)
                if first_rows < ARGS.fleet_size:
                    self.assertIn("The first 200 of %d tools" % ARGS.fleet_size,
                                  driver.find_element("id", "more").text)
                self.assertIn("%d tools on" % ARGS.fleet_size,
                              driver.find_element("id", "fleet-summary").text)
                paint = driver.execute_script(
                    "const p = {}; for (const e of performance"
                    ".getEntriesByType('paint')) p[e.name] = e.startTime;"
                    "return p;")
                # Then every row: "Show all", until the last one is painted.
                start = driver.execute_script(
                    "window.allPainted = null;"
                    "const t = performance.now();"
                    "document.getElementById('show-all').click();"
                    "requestAnimationFrame(() => setTimeout(() =>"
                    " window.allPainted = performance.now() - t, 0));"
                    "return t;") if first_rows < ARGS.fleet_size else None
                every = wait_for(driver, lambda d: d.execute_script(
                    "return window.allPainted"), "every row") if start else 0
                self.assertEqual(len(rows(driver)), ARGS.fleet_size)
                runs.append((paint.get("first-contentful-paint", float("nan")),
                             drawn["fetchedMs"], drawn["ms"], every,
                             drawn["domMs"]))
            column = lambda i: ", ".join("%.0f" % r[i] for r in runs)
            print("%d-tool fleet, 3 loads after a first one, ms from "
                  "navigation (load average %.1f): first "
                  "contentful paint %s; list fetched %s; table in the DOM %s; "
                  "the fleet painted (summary, first 200 rows) %s, median "
                  "%.0f; then all %d rows painted in %s more"
                  % (ARGS.fleet_size, os.getloadavg()[0], column(0), column(1),
                     column(4), column(2),
                     statistics.median(r[2] for r in runs), ARGS.fleet_size,
                     column(3)), flush=True)
        finally:
            if driver:
                driver.quit()
            server.stop()
            shutil.rmtree(folder, ignore_errors=True)


def main():
    global ARGS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", required=True)
    parser.add_argument("--cli", required=True)
    parser.add_argument("--datasets", required=True)
    parser.add_argument("--screenshots", default="")
    parser.add_argument("--fleet-size", type=int, default=1000)
    parser.add_argument("--only",
                        choices=("PageTest", "TokenTest", "FleetSpeedTest"),
                        help="run only these tests (e.g. FleetSpeedTest to "
                        "measure the first paint)")
    ARGS = parser.parse_args()
    for name in ("server", "cli", "datasets"):
        setattr(ARGS, name, os.path.abspath(getattr(ARGS, name)))
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.path.exists(p)]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        print("skipped: %s not installed (apt-get install chromium "
              "chromium-driver python3-selenium)" % ", ".join(missing))
        return SKIP
    keep = bool(ARGS.screenshots)
    if not keep:
        ARGS.screenshots = tempfile.mkdtemp(prefix="tcpcal_web_shots_")
    os.makedirs(ARGS.screenshots, exist_ok=True)
    suite = unittest.TestSuite()
    loader = unittest.TestLoader()
    for case in (PageTest, TokenTest, FleetSpeedTest):
        if ARGS.only in (None, case.__name__):
            suite.addTests(loader.loadTestsFromTestCase(case))
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not keep:
        shutil.rmtree(ARGS.screenshots, ignore_errors=True)
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
