#!/usr/bin/python3
"""The markdown tables of bench/run_benchmark.sh, from its scratch directory.

    benchmark_tables.py WORK RUNS.tsv IMAGES.tsv > table.md

RUNS.tsv, one line per mesh: tool, image key, angle, h, facet_distance,
threads, mesher exit status, run name, check exit status ("-": not checked).
WORK/NAME.time holds /usr/bin/time's "wall peak_kB user system" (last line),
WORK/NAME.load the 1-min load average before and after, WORK/NAME.report.json
the mesher's report (hord --report, cgal_mesh3's JSON line),
WORK/NAME.check.json hord check's. IMAGES.tsv: key, label, path, dims text.

Tables: every run; per image, hord's wall time and peak memory divided by the
fastest CGAL run at facet_distance 0.5 (REFERENCE_D); the scale row (an
upsampled aal against aal at the same hord setting). Nothing is made up: a
missing measurement is "n/a" and a failed run says so.
"""
import json
import os
import re
import sys

REFERENCE_D = "0.5"   # the CGAL reference: facet_distance 0.5 voxel
SCALE_TARGET = 2.0    # the issue: the upsampled image in at most 2x aal's time

work, runs_path, images_path = sys.argv[1:4]


def load_json(name):
    try:
        with open(os.path.join(work, name)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def read_time(name):
    """(wall s, peak MB, cpu s) from NAME.time, or Nones."""
    try:
        fields = open(os.path.join(work, name + ".time")).read().split()
        wall, kb, user, system = (float(x) for x in fields[-4:])
        return wall, kb / 1024, user + system
    except (OSError, ValueError):
        return None, None, None


def read_load(name):
    try:
        la = open(os.path.join(work, name + ".load")).read().split()
        return f"1-min load average {la[0]} before, {la[1]} after"
    except (OSError, IndexError):
        return "load average not recorded"


def fmt_h(h):
    if h and h.get("infinite"):
        return "∞ (a material is missing)"
    if not h or not h.get("defined", True) or h.get("hi_voxels") is None:
        return "n/a"
    return f"{h['hi_voxels']:.2f}"


def num(x, digits=1):
    return "n/a" if x is None else f"{x:.{digits}f}"


def ratio(a, b):
    return None if a is None or b is None or b <= 0 else a / b


images = {}
for line in open(images_path):
    key, label, path, dims = (line.rstrip("\n").split("\t") + [""] * 4)[:4]
    images[key] = {"label": label, "path": path, "dims": dims}


def is_scaled(key):
    return re.fullmatch(r"aal-x\d+", key) is not None


def image_label(key):
    return images.get(key, {}).get("label", key)


runs = []
for line in open(runs_path):
    tool, key, angle, h, d, threads, st, name, cst = line.rstrip("\n").split("\t")
    wall, mem, cpu = read_time(name)
    r = {"tool": tool, "key": key, "angle": angle, "h": h, "d": d, "threads": threads, "status": st,
         "name": name, "check_status": cst, "wall": wall, "mem": mem, "cpu": cpu,
         "check": load_json(name + ".check.json") if cst != "-" else None,
         "report": load_json(name + ".report.json"), "load": read_load(name)}
    r["ok"] = st == "0" and r["check"] is not None
    if tool == "hord":
        r["params"] = f"--angle {angle} --hausdorff {h}"
    else:
        r["params"] = (f"facet_distance {d}, facet_size 3, cell_size 3, "
                       f"{threads} thread{'s' if threads != '1' else ''}")
    runs.append(r)

out = []
p = out.append

# --- every run -------------------------------------------------------------
p("| tool | image | parameters | wall time (s) | CPU time (s) | peak memory (MB) | tetrahedra | "
  "min dihedral (°) | h(M,I) ≤ (native voxels) | h(I,M) ≤ (native voxels) | topology |")
p("|---|---|---|---|---|---|---|---|---|---|---|")
for r in runs:
    head = [r["tool"], image_label(r["key"]), r["params"], num(r["wall"]), num(r["cpu"]), num(r["mem"], 0)]
    c = r["check"]
    if c is None:
        why = f"mesher exit {r['status']}" if r["status"] != "0" else "check failed"
        p("| " + " | ".join(head + ["–", "–", "–", "–", f"**failed** ({why})"]) + " |")
        continue
    fid = c.get("fidelity") or {}
    topo = c.get("topology") or {}
    n = len(topo.get("mismatches", []))
    t = "match" if topo.get("match") else f"{n} mismatch{'es' if n != 1 else ''}"
    if not c["validity"].get("valid", True):
        t += ", INVALID mesh"
    if r["status"] != "0":
        t += f" (mesher exit {r['status']})"
    p("| " + " | ".join(head + [f"{c['validity']['cells']:,}", f"{c['quality']['min_angle']:.2f}",
                                fmt_h(fid.get("h_mesh_image")), fmt_h(fid.get("h_image_mesh")), t]) + " |")
p("")

p("Images, and what hord check measured the distances against:")
p("")
for key, v in images.items():
    refs = sorted({r["check"]["reference"] for r in runs
                   if r["key"] == key and r["check"] and r["check"].get("reference")})
    p(f"- {v['label']}: `{v['path']}` ({v['dims']}); " + ("; ".join(refs) if refs else "not checked"))
p("")

# --- hord / best CGAL, per image --------------------------------------------
p(f"## hord against the fastest CGAL run at facet_distance {REFERENCE_D}")
p("")
p(f"Per image, the reference is the fastest successful CGAL Mesh_3 run at facet_distance {REFERENCE_D} voxel, "
  "facet_size = cell_size = 3 voxels, perturb + exude (1 or 2 threads, whichever was faster in this run); "
  "ratios are hord's wall time and peak memory divided by that run's (below 1: hord is faster / smaller). "
  "The acceptance setting is `--angle 15 --hausdorff 2` (and `--hausdorff 1`).")
p("")
p("| image | hord setting | hord wall (s) | hord peak (MB) | reference CGAL run | CGAL wall (s) | CGAL peak (MB) | "
  "time ratio (hord / CGAL) | memory ratio (hord / CGAL) |")
p("|---|---|---|---|---|---|---|---|---|")
best = {}
for key in images:
    cands = [r for r in runs if r["tool"] != "hord" and r["key"] == key and r["d"] == REFERENCE_D
             and r["status"] == "0" and r["wall"] is not None]
    best[key] = min(cands, key=lambda r: r["wall"]) if cands else None
    if is_scaled(key) and not any(r["tool"] != "hord" and r["key"] == key for r in runs):
        continue  # the scale image without CGAL runs (BENCH_SCALE_CGAL=0): in the scale table only
    for r in (x for x in runs if x["tool"] == "hord" and x["key"] == key):
        b = best[key]
        accept = " (acceptance)" if r["angle"] == "15" and r["h"] in ("1", "2") else ""
        setting = r["params"] + accept + ("" if r["ok"] else " **failed**")
        if b is None:
            p(f"| {image_label(key)} | {setting} | {num(r['wall'])} | {num(r['mem'], 0)} | "
              f"none (no successful CGAL run at facet_distance {REFERENCE_D}) | n/a | n/a | n/a | n/a |")
            continue
        tr, mr = (ratio(r["wall"], b["wall"]), ratio(r["mem"], b["mem"])) if r["ok"] else (None, None)
        p(f"| {image_label(key)} | {setting} | {num(r['wall'])} | {num(r['mem'], 0)} | {b['threads']} thread"
          f"{'s' if b['threads'] != '1' else ''} | {num(b['wall'])} | {num(b['mem'], 0)} | "
          f"{num(tr, 2)} | {num(mr, 2)} |")
p("")

# --- scale row ---------------------------------------------------------------
scaled = [k for k in images if is_scaled(k)]
if scaled:
    p("## Scale: aal upsampled")
    p("")
    p(f"hord on aal upsampled by nearest neighbour (every voxel repeated per axis, spacing divided, same world box) "
      f"against hord on aal at the same setting (distances in voxels of each image); the issue wants at most "
      f"{SCALE_TARGET:g}x aal's time.")
    p("")
    p("| image | voxels | hord setting | wall (s) | peak (MB) | aal wall (s) | aal peak (MB) | time ratio (upsampled / aal) |"
      " memory ratio | within the target |")
    p("|---|---|---|---|---|---|---|---|---|---|")
    for key in scaled:
        dims = re.search(r"(\d+)x(\d+)x(\d+)", images[key]["dims"])
        nvox = f"{int(dims[1]) * int(dims[2]) * int(dims[3]) / 1e6:.1f} M ({dims[0]})" if dims else "n/a"
        for r in (x for x in runs if x["tool"] == "hord" and x["key"] == key):
            base = next((x for x in runs if x["tool"] == "hord" and x["key"] == "aal"
                         and x["angle"] == r["angle"] and x["h"] == r["h"]), None)
            both_ok = r["ok"] and base is not None and base["ok"]
            tr = ratio(r["wall"], base["wall"]) if both_ok else None
            mr = ratio(r["mem"], base["mem"]) if both_ok else None
            if base is not None and not both_ok:
                verdict = "n/a (a run failed)"
            elif tr is None:
                verdict = "n/a (no aal run at this setting)"
            else:
                verdict = "yes" if tr <= SCALE_TARGET else "**no**"
            p(f"| {image_label(key)} | {nvox} | {r['params']} | {num(r['wall'])} | {num(r['mem'], 0)} | "
              f"{num(base['wall']) if base else 'n/a'} | {num(base['mem'], 0) if base else 'n/a'} | "
              f"{num(tr, 2)} | {num(mr, 2)} | {verdict} |")
        for r in (x for x in runs if x["tool"] != "hord" and x["key"] == key):  # BENCH_SCALE_CGAL=1
            b = next((x for x in runs if x["tool"] != "hord" and x["key"] == "aal"
                      and x["d"] == r["d"] and x["threads"] == r["threads"]), None)
            failed = "" if r["status"] == "0" else " **failed**"
            p(f"| {image_label(key)} | {nvox} | CGAL Mesh_3 {r['params']}{failed} | {num(r['wall'])} | {num(r['mem'], 0)} | "
              f"{num(b['wall']) if b else 'n/a'} | {num(b['mem'], 0) if b else 'n/a'} | "
              f"{num(ratio(r['wall'], b['wall']) if b else None, 2)} | "
              f"{num(ratio(r['mem'], b['mem']) if b else None, 2)} | – |")
    p("")

# --- where the time went -------------------------------------------------------
p("Time inside the wall time, and the 1-min load average of the machine before and after each run "
  "(other work running at the same time inflates the wall times):")
p("")
for r in runs:
    rep = r["report"] or {}
    where = f"{r['tool'].split()[0]}, {image_label(r['key'])}, {r['params']}"
    if r["tool"] == "hord":
        secs = rep.get("seconds")
        if isinstance(secs, dict):
            parts = ", ".join(f"{k} {v:.1f}" for k, v in secs.items() if isinstance(v, (int, float)))
        else:
            parts = "not reported"
        p(f"- {where}: stages (s): {parts}; {r['load']}")
    elif "seconds" in rep:
        cpu = f", CPU {rep['cpu_seconds']:.1f} s" if isinstance(rep.get("cpu_seconds"), (int, float)) else ""
        p(f"- {where}: make_mesh_3 {rep['seconds']:.1f} s{cpu} ({rep.get('concurrency', '?')}); {r['load']}")
    else:
        p(f"- {where}: no JSON line from cgal_mesh3; {r['load']}")

print("\n".join(out))
