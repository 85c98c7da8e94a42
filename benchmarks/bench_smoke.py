#!/usr/bin/env python3
"""Smoke test of tcpcal-bench: runs every subcommand on small inputs and checks
what it wrote. JSON is parsed strictly (NaN / Infinity are refused: the writer
must turn non-finite numbers into null), key figures must be present and
finite, every SVG must parse as XML with an <svg> root and drawn series, every
Markdown summary must exist. `load` runs small against a tcpcal-server it
starts itself (the one built beside tcpcal-bench) and against one started
here (--server, --server-pid), and is interrupted by SIGINT and SIGTERM
(it must clean up and exit within seconds). No timing assertions otherwise.

usage: bench_smoke.py TCPCAL_BENCH OUT_DIR DATASETS_DIR
"""
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"
ESTIMATORS = ["closed_form", "pairwise_avg", "pivot_ls", "huber", "cauchy",
              "soft_l1", "tukey"]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def run(args, expect=0):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, timeout=100)
    check(p.returncode == expect,
          f"{' '.join(args[1:])}: exit {p.returncode}, expected {expect}\n"
          f"{p.stderr[-2000:]}")
    return p


def refuse_constant(name):
    raise ValueError(f"non-JSON constant {name}")


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f, parse_constant=refuse_constant)


def finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and \
        math.isfinite(x)


def check_outputs(directory, subcommand, min_svgs):
    doc = None
    path = os.path.join(directory, subcommand + ".json")
    try:
        doc = load_json(path)
    except (OSError, ValueError) as e:
        check(False, f"{path}: {e}")
    md = os.path.join(directory, subcommand + ".md")
    check(os.path.isfile(md) and os.path.getsize(md) > 100,
          f"{md} missing or empty")
    svgs = sorted(f for f in os.listdir(directory) if f.endswith(".svg"))
    check(len(svgs) >= min_svgs,
          f"{directory}: {len(svgs)} SVGs, expected >= {min_svgs}")
    for name in svgs:
        try:
            root = ET.parse(os.path.join(directory, name)).getroot()
        except ET.ParseError as e:
            check(False, f"{name}: not well-formed XML: {e}")
            continue
        check(root.tag == SVG + "svg", f"{name}: root is {root.tag}")
        series = [g for g in root.iter(SVG + "g")
                  if g.get("class") == "series"]
        check(any(len(g) > 0 for g in series), f"{name}: no series drawn")
        lines = sum(len(g.findall(SVG + "polyline")) for g in series)
        # The accuracy plots show one point per dataset: the datasets are
        # not a series, so no line may join them. Every other plot is along
        # a real series (sweep values, pose counts, concurrency).
        if name.startswith("accuracy_"):
            check(lines == 0, f"{name}: {lines} lines join datasets")
        else:
            check(lines > 0, f"{name}: no line along its series")
        check(len(root.findall(f".//{SVG}text")) > 5,
              f"{name}: no axis labels or legend")
    if os.path.isfile(md):
        with open(md, encoding="utf-8") as f:
            check_number_formats(md, f.read())
    return doc


# A table cell that is a number: fixed-point, thousands grouped, optionally
# followed by a bracketed note ("1.01 (3)", "1.53 ✗ (0/1 as expected)").
NUMBER_CELL = re.compile(r"^-?\d{1,3}(?:,\d{3})*(?:\.(\d+))?(?: [(✗].*)?$")
SCIENTIFIC = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?e[+-]?\d+(?![\w.])")


def check_number_formats(path, text):
    """Every Markdown table: no number in exponent form, and within a column
    every number with the same decimals (one format per column)."""
    rows = []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            rows.append([c.strip() for c in
                         re.split(r"(?<!\\)\|", line.strip())[1:-1]])
            continue
        if len(rows) >= 3:
            header, body = rows[0], rows[2:]
            for col, name in enumerate(header):
                decimals = set()
                for row in body:
                    cell = row[col] if col < len(row) else ""
                    check(not SCIENTIFIC.search(cell),
                          f"{path}: column '{name}': '{cell}' in exponent "
                          f"form")
                    m = NUMBER_CELL.match(cell)
                    if m:
                        decimals.add(len(m.group(1) or ""))
                check(len(decimals) <= 1,
                      f"{path}: column '{name}' mixes {sorted(decimals)} "
                      f"decimals")
        rows = []


def check_stats(where, s, answered, latency=True, results=True):
    check(s.get("answered") == answered,
          f"{where}: answered {s.get('answered')}, expected {answered}")
    check(s.get("error_count") == 0 and s.get("errors") == {},
          f"{where}: errors {s.get('errors')}")
    check(finite(s.get("throughput_per_s")) and s["throughput_per_s"] > 0,
          f"{where}: throughput_per_s")
    if results:
        check(s.get("result_statuses") == {"STATUS_OK": answered},
              f"{where}: result_statuses {s.get('result_statuses')}")
    if latency:
        lat = s.get("latency_us") or {}
        qs = [lat.get(k) for k in ["p50", "p90", "p99", "max"]]
        check(all(finite(q) and q > 0 for q in qs) and qs == sorted(qs),
              f"{where}: latency percentiles {lat}")
        check(lat.get("samples") == answered, f"{where}: latency samples")
    else:
        check(s.get("latency_us") is None, f"{where}: latency should be null")


def check_load(bench, out):
    # Bad usage is refused before any server starts.
    run([bench, "load", "--duration", "0"], expect=2)
    run([bench, "load", "--duration", "1", "--requests", "5"], expect=2)
    run([bench, "load", "--modes", "unary,bogus"], expect=2)
    p = run([bench, "load", "--server-binary", "/nonexistent/tcpcal-server",
             "--out", os.path.join(out, "load_bad")], expect=2)
    check("no tcpcal-server at /nonexistent" in p.stderr,
          f"load: unclear missing-server error: {p.stderr[-300:]}")

    # A spawned server, every mode, small.
    ld = os.path.join(out, "load")
    run([bench, "load", "--out", ld, "--requests", "200", "--clients", "1,2",
         "--streams", "1,2", "--batch-size", "50", "--robots", "20",
         "--tools", "2"])
    doc = check_outputs(ld, "load", 3)
    if doc:
        srv = doc.get("server", {})
        check(srv.get("spawned") is True, "load: server not spawned")
        check(srv.get("exit_status") == 0,
              f"load: server exit {srv.get('exit')}")
        check(finite(srv.get("peak_memory_kb")) and srv["peak_memory_kb"] > 0,
              "load: peak_memory_kb")
        cases = doc.get("unary", {}).get("cases", [])
        check([c.get("clients") for c in cases] == [1, 2], "load: unary cases")
        for c in cases:
            w = f"load unary {c.get('clients')}"
            check_stats(w + " calibrate", c.get("calibrate", {}), 200)
            check_stats(w + " echo", c.get("echo", {}), 200, results=False)
            for k in ["latency_ratio_p50", "latency_ratio_p99",
                      "throughput_ratio"]:
                check(finite(c.get(k)) and c[k] > 0, f"{w}: {k}")
        cases = doc.get("stream", {}).get("cases", [])
        check([c.get("streams") for c in cases] == [1, 2],
              "load: stream cases")
        for c in cases:
            w = f"load stream {c.get('streams')}"
            check_stats(w + " calibrate", c.get("calibrate", {}), 200)
            check_stats(w + " echo", c.get("echo", {}), 200, latency=False,
                        results=False)
            check(finite(c.get("throughput_ratio")), f"{w}: ratio")
        f = doc.get("fleet", {})
        check(f.get("problems") == 40, "load: fleet problems")
        check_stats("load fleet calibrate", f.get("calibrate", {}), 40)
        check_stats("load fleet echo", f.get("echo", {}), 40, latency=False,
                    results=False)
        check(finite(f.get("calibrate", {}).get("server_vmhwm_kb_after")),
              "load: fleet VmHWM")
        targets = {t.get("name"): t for t in doc.get("targets", [])}
        check(sorted(targets) == sorted(
            ["unary_p50_ratio", "fleet_problems_per_s",
             "stream_problems_per_s", "unary_8_over_1", "stream_8_over_1"]) and
            all(t.get("verdict") in ("holds", "does not hold")
                for n, t in targets.items() if finite(t.get("measured"))),
            f"load: targets {targets}")
        for n in ["unary_p50_ratio", "fleet_problems_per_s",
                  "stream_problems_per_s"]:
            check(finite(targets.get(n, {}).get("measured")),
                  f"load: target {n} not measured")
        for n in ["unary_8_over_1", "stream_8_over_1"]:
            t = targets.get(n, {})
            check(t.get("measured") is None and
                  t.get("verdict") == "not measured",
                  f"load: {n} judged without 8 clients: {t}")

    # A server started here, given by --server and --server-pid.
    server = os.path.join(os.path.dirname(os.path.abspath(bench)), "..",
                          "server", "tcpcal-server")
    db = os.path.join(out, "load_ext", "tools.db")
    os.makedirs(os.path.dirname(db), exist_ok=True)
    proc = subprocess.Popen([server, "--listen=127.0.0.1:0", "--db=" + db,
                             "--echo"],
                            stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        line = proc.stdout.readline()
        check(line.startswith("tcpcal-server listening on "),
              f"external server: {line!r}")
        address = line.split()[-1]
        ext = os.path.join(out, "load_ext", "out")
        run([bench, "load", "--out", ext, "--server", address,
             "--server-pid", str(proc.pid), "--modes", "unary", "--requests",
             "50", "--clients", "1"])
        doc = check_outputs(ext, "load", 2)
        if doc:
            srv = doc.get("server", {})
            check(srv.get("spawned") is False and srv.get("address") ==
                  address, f"load --server: server {srv}")
            check(finite(srv.get("peak_memory_kb")),
                  "load --server-pid: peak memory")
            check("stream" not in doc and "fleet" not in doc,
                  "load --modes unary ran other modes")
            check_stats("load --server unary",
                        doc["unary"]["cases"][0]["calibrate"], 50)
    finally:
        proc.send_signal(signal.SIGTERM)
        check(proc.wait(timeout=30) == 0, "external server: exit status")


def check_load_interrupted(bench, out, sig, expect, group):
    """`load` stopped by a signal in a 30 s case: it stops its server, removes
    the server's folder and exits 128 + the signal, within seconds. group:
    the signal goes to the whole process group, server included, as a
    terminal's Ctrl-C does; else to the bench alone, as kill(1) does."""
    name = signal.Signals(sig).name
    err_path = os.path.join(out, f"load_{name}.err")
    with open(err_path, "w+") as err:
        proc = subprocess.Popen(
            [bench, "load", "--out", os.path.join(out, f"load_{name}"),
             "--modes", "unary", "--clients", "1", "--duration", "30"],
            stdout=subprocess.DEVNULL, stderr=err, text=True,
            start_new_session=True)
        try:
            # "tcpcal-bench load: started BINARY --listen=... --db=DIR/tools.db
            # --echo (pid N) on HOST:PORT" once its server listens.
            started = None
            deadline = time.monotonic() + 30
            while started is None and time.monotonic() < deadline and \
                    proc.poll() is None:
                time.sleep(0.05)
                err.seek(0)
                started = re.search(r"started .* --db=(\S+)/tools\.db "
                                    r"(?:\S+ )*\(pid (\d+)\)", err.read())
            check(started is not None,
                  f"load {name}: no server started: {err.read()[-500:]}")
            if started is None:
                return
            folder, pid = started.group(1), int(started.group(2))
            check(os.path.isdir(folder), f"load {name}: no folder {folder}")
            time.sleep(0.5)  # into the first case
            if group:
                os.killpg(proc.pid, sig)
            else:
                proc.send_signal(sig)
            start = time.monotonic()
            try:
                code = proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                code = None
            took = time.monotonic() - start
            err.seek(0)
            text = err.read()
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    check(code == expect,
          f"load {name}: exit {code} after {took:.1f} s, expected {expect}\n"
          f"{text[-1000:]}")
    check(took < 10, f"load {name}: took {took:.1f} s to stop")
    check(text.endswith("tcpcal-bench load: interrupted\n"),
          f"load {name}: stderr ends {text[-300:]!r}")
    check(not os.path.exists(folder), f"load {name}: {folder} left behind")
    check(not os.path.exists(f"/proc/{pid}"),
          f"load {name}: server {pid} still there")
    check(not os.path.exists(os.path.join(out, f"load_{name}", "load.json")),
          f"load {name}: wrote a report")


def main():
    bench, out, datasets = sys.argv[1:4]
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)

    # Usage and help.
    p = run([bench, "--help"])
    for sub in ["accuracy", "sweep", "generate", "speed", "load"]:
        check(sub in p.stdout, f"--help does not list {sub}")
        q = run([bench, sub, "--help"])
        check("--out" in q.stdout, f"{sub} --help does not list --out")
        # One spelling rule: kebab-case; the old snake_case spellings are
        # hidden aliases, never shown.
        snake = re.findall(r"--[a-z0-9]+_[a-z0-9_]+", q.stdout)
        check(not snake, f"{sub} --help shows {snake}")
    run([bench, "no_such_subcommand"], expect=2)
    run([bench, "sweep", "--no_such_flag=1"], expect=2)
    run([bench, "sweep", "--trials=0"], expect=2)
    p = run([bench, "accuracy", "--reference-tpc", "1,2,3", "x"], expect=2)
    check("did you mean --reference-tcp?" in p.stderr,
          f"accuracy --reference-tpc: {p.stderr!r}")
    p = run([bench, "sweep", "--base-sigma", "0"], expect=2)
    check(p.stderr.startswith("tcpcal-bench sweep: --base-sigma: '0' is not"),
          f"sweep --base-sigma 0: {p.stderr!r}")

    # generate: a small dataset with planted outliers, plus a broken log.
    gen = os.path.join(out, "gen")
    run([bench, "generate", "--out", gen, "--name", "smoke", "--problems",
         "3", "--poses", "16", "--sigma", "0.1", "--outlier-fraction", "0.2",
         "--seed", "7"])
    # The old spellings still work, to the same files.
    old = os.path.join(out, "gen_old_spelling")
    run([bench, "generate", "--out", old, "--name", "smoke", "--problems",
         "3", "--poses", "16", "--sigma", "0.1", "--outlier_fraction", "0.2",
         "--seed", "7", "--reference_tcp", "0,0,250", "--tilt_max", "50"])
    for name in ["smoke.csv", "smoke.truth.json"]:
        with open(os.path.join(gen, name), "rb") as f, \
                open(os.path.join(old, name), "rb") as g:
            check(f.read() == g.read(), f"generate, old spellings: {name}")
    doc = check_outputs(gen, "generate", 0)
    if doc:
        check(doc["summary"]["problems"] == 3, "generate: problems")
        check(finite(doc["summary"]["crlb_tcp_rms_mm"]), "generate: CRLB")
    truth = load_json(os.path.join(gen, "smoke.truth.json"))
    check(len(truth["problems"]) == 3, "generate: truth problems")
    with open(os.path.join(gen, "broken.csv"), "w") as f:
        f.write("x,y,z,qw,qx,qy\n1,2,3,1,0,0\n")
    # A fleet of 12 problems none of which can be solved (a bad row each).
    with open(os.path.join(gen, "bad_fleet.csv"), "w") as f:
        f.write("robot,tool,group,role,x,y,z,qw,qx,qy,qz\n")
        for i in range(12):
            for k in range(4):
                role = "tool" if k else "toolz"
                f.write(f"cell{i:02d},weld,0,{role},{k},0,0,1,0,0,0\n")

    # accuracy on the generated logs, a shared one and a real recording.
    acc = os.path.join(out, "acc")
    run([bench, "accuracy", "--out", acc, gen,
         os.path.join(datasets, "four_point.csv"),
         os.path.join(datasets, "real", "lsqr_pivot_481.csv"),
         "--reference-tcp", "0,0,250"])
    run([bench, "accuracy", "--out", os.path.join(out, "acc_old"),
         "--reference_tcp=0,0,250", "--noper_problem",
         os.path.join(datasets, "four_point.csv")])
    doc = load_json(os.path.join(out, "acc_old", "accuracy.json"))
    check("per_problem" not in
          doc["datasets"]["four_point.csv"]["estimators"]["cauchy"],
          "accuracy --noper_problem")
    doc = check_outputs(acc, "accuracy", 2)
    if doc:
        d = doc["datasets"]
        check("error" in d.get("broken.csv", {}), "broken.csv not reported")
        g = d.get("smoke.csv", {}).get("estimators", {})
        for e in ESTIMATORS:
            r = g.get(e, {})
            check(r.get("status_ok") == 3, f"smoke.csv {e}: status_ok")
            check(r.get("as_expected") == 3, f"smoke.csv {e}: as_expected")
            for key in ["rms_error_mm", "error_over_crlb", "chi2_crlb_mean",
                        "seconds_total"]:
                check(finite(r.get(key)), f"smoke.csv {e}: {key} not finite")
            check(len(r.get("per_problem", [])) == 3,
                  f"smoke.csv {e}: per_problem")
        for e in ["huber", "cauchy", "soft_l1", "tukey"]:
            r = g.get(e, {})
            check(r.get("outliers_missed") == 0, f"smoke.csv {e}: missed")
            check(finite(r.get("error_over_crlb")) and
                  r["error_over_crlb"] < 5, f"smoke.csv {e}: error/CRLB")
        f = d.get("four_point.csv", {}).get("estimators", {})
        check(f.get("cauchy", {}).get("as_expected") == 1, "four_point")
        real = d.get("lsqr_pivot_481.csv", {}).get("estimators", {})
        dp = real.get("pivot_ls", {}).get("delta_published_mm")
        check(finite(dp) and dp < 0.01,
              f"lsqr_pivot_481: pivot_ls vs published {dp}")
        check(doc["summary"]["files_failed"] == 1, "files_failed")
        errors = d.get("bad_fleet.csv", {}).get("problem_errors", [])
        check(len(errors) == 12, f"bad_fleet.csv: {len(errors)} problem errors")
        check(doc["summary"]["files_without_solvable_problem"] == 1,
              "files_without_solvable_problem")
    with open(os.path.join(acc, "accuracy.md"), encoding="utf-8") as f:
        md = f.read()
    rows = [line for line in md.splitlines()
            if line.startswith("| `bad_fleet.csv` |")]
    check(len(rows) == 1 and "| 12 | cell00/weld:" in rows[0],
          f"accuracy.md: the 12-problem fleet as {len(rows)} rows: {rows}")
    rows = [line for line in md.splitlines()
            if line.startswith("| `smoke.csv` |")]
    check(len(rows) == 1, f"accuracy.md: smoke.csv (3 problems) as "
          f"{len(rows)} overview rows")

    # sweep: every sweep, few points, few draws.
    sw = os.path.join(out, "sweep")
    run([bench, "sweep", "--out", sw, "--geometries", "2", "--trials", "6",
         "--noise-values", "0.05,0.5", "--pose-values", "6,30",
         "--tilt-values", "20,50", "--outlier-values", "0,0.2",
         "--outlier-size-values", "3,30", "--repetition-values", "1,3"])
    doc = check_outputs(sw, "sweep", 12)
    if doc:
        names = ["noise", "poses", "tilt", "outliers", "outlier_size",
                 "repetitions"]
        for name in names:
            points = doc["sweeps"].get(name, {}).get("points", [])
            check(len(points) == 2, f"sweep {name}: points")
            for pt in points:
                for e in ESTIMATORS:
                    r = pt.get(e, {})
                    check(r.get("draws") == 12, f"sweep {name} {e}: draws")
                    if name in ("noise", "poses", "tilt", "repetitions") or \
                            e in ("huber", "cauchy", "soft_l1", "tukey"):
                        for key in ["rms_error_over_crlb", "calibration"]:
                            check(finite(r.get(key)),
                                  f"sweep {name} x={pt['x']} {e}: {key}")

    # speed: two pose counts, short.
    sp = os.path.join(out, "speed")
    run([bench, "speed", "--out", sp, "--poses", "4,200", "--min-time",
         "0.01"])
    doc = check_outputs(sp, "speed", 2)
    if doc:
        check(len(doc["cases"]) == 2, "speed: cases")
        for c in doc["cases"]:
            for e in ["closed_form", "pivot_ls", "cauchy"]:
                t = c.get(e, {})
                check(finite(t.get("median_s")) and t["median_s"] > 0,
                      f"speed {c.get('poses')} {e}: median_s")
                check(t.get("status") == "OK", f"speed {e}: status")
            check(finite(c.get("ratio_cauchy_over_closed_form")),
                  "speed: ratio")

    check_load(bench, out)
    check_load_interrupted(bench, out, signal.SIGINT, 130, group=True)
    check_load_interrupted(bench, out, signal.SIGTERM, 143, group=False)

    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
