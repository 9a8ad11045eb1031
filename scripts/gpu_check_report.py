#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The JSON report of scripts/gpu_check.sh from its ctest JUnit file and bench runs.

runs.tsv: one line per bench run, NAME <tab> BENCH ARGS <tab> JSON FILE (empty when the run
failed); the first is the default kernels. "fastest" names, per workload, the alternative with
the lowest frame_ms median among the runs that do the same work (every run but "dqs", which
skins differently and is reported as a ratio to the default run instead).
"""
import argparse
import json
import sys
import xml.etree.ElementTree as ET


def tests_summary(junit_path):
    try:
        root = ET.parse(junit_path).getroot()
    except (OSError, ET.ParseError) as e:
        return {"ok": False, "error": f"no ctest results: {e}"}
    passed, failed, skipped = 0, [], 0
    for case in root.iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None or case.get("status") == "fail":
            failed.append(case.get("name"))
        elif case.find("skipped") is not None or case.get("status") in ("notrun", "disabled"):
            skipped += 1
        else:
            passed += 1
    return {"ok": not failed and passed > 0, "passed": passed, "failed": len(failed), "skipped": skipped,
            "failed_tests": failed}


def frame_medians(bench):
    out = {}
    for name, w in bench.get("workloads", {}).items():
        if isinstance(w, dict) and isinstance(w.get("frame_ms"), dict):
            out[name] = w["frame_ms"]["median"]
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device-index", required=True)
    p.add_argument("--device-type", required=True)
    p.add_argument("--device-name", required=True)
    p.add_argument("--forced-cpu", required=True, choices=["0", "1"])
    p.add_argument("--commit", required=True)
    p.add_argument("--junit", required=True)
    p.add_argument("--runs", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()

    alternatives = []
    default_bench = None
    with open(a.runs, encoding="utf-8") as f:
        for line in f:
            name, args, path = line.rstrip("\n").split("\t")
            entry = {"name": name, "bench_args": args.split(), "ok": bool(path)}
            if path:
                with open(path, encoding="utf-8") as jf:
                    bench = json.load(jf)
                entry["compose_scheme"] = bench.get("compose_scheme")
                entry["chunk_instances"] = bench.get("chunk_instances")
                entry["frame_ms_median"] = frame_medians(bench)
                if default_bench is None and name == "default":
                    default_bench = bench
            alternatives.append(entry)

    default_ms = frame_medians(default_bench) if default_bench else {}
    fastest = {}
    for entry in alternatives:
        if not entry["ok"] or entry["name"] == "dqs":
            continue
        for workload, ms in entry["frame_ms_median"].items():
            best = fastest.get(workload)
            if best is None or ms < best["frame_ms_median"]:
                fastest[workload] = {"name": entry["name"], "bench_args": entry["bench_args"], "frame_ms_median": ms}
    for workload, best in fastest.items():
        if default_ms.get(workload):
            best["vs_default"] = best["frame_ms_median"] / default_ms[workload]
    dqs_ratio = {}
    for entry in alternatives:
        if entry["name"] == "dqs" and entry["ok"]:
            for workload, ms in entry["frame_ms_median"].items():
                if default_ms.get(workload):
                    dqs_ratio[workload] = ms / default_ms[workload]

    tests = tests_summary(a.junit)
    report = {
        "commit": a.commit,
        "device": {"index": int(a.device_index), "type": a.device_type, "name": a.device_name},
        "forced_cpu_device": a.forced_cpu == "1",
        "note": "smoke test on a CPU device, not a GPU check" if a.forced_cpu == "1" else "",
        "tests": tests,
        "bench": default_bench,
        "alternatives": alternatives,
        "fastest": fastest,
        "dqs_over_default_frame_ms": dqs_ratio,
        "ok": tests["ok"] and all(e["ok"] for e in alternatives) and default_bench is not None,
    }
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
        f.write("\n")
    for workload, best in sorted(fastest.items()):
        print(f"gpu_check: {workload}: fastest {best['name']} ({best['frame_ms_median']:.3f} ms)", file=sys.stderr)
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
