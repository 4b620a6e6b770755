#!/usr/bin/env python3
"""Where a build's time goes, from tools/ci/tu_time.sh's log and the build folder's build.ninja.

Prints the slowest translation units, CPU time (user+sys) per area (src, tests, benchmarks,
examples, python, links) and the wall time of the whole build on N idle cores by list scheduling
the build graph twice: "ninja" (a target's objects start as soon as its generated files exist)
and "make" (the Makefile generator: a target's objects wait until every target it depends on is
built). Steps missing from the log are given their area's mean, and are counted and reported.

  build_schedule.py BUILD_DIR TU_TIMES_LOG [--cores 2] [--top 25] [--scale tests=0.6 ...]
"""
import argparse, collections, heapq, re, statistics

ap = argparse.ArgumentParser()
ap.add_argument("build_dir"); ap.add_argument("log")
ap.add_argument("--cores", type=int, default=2); ap.add_argument("--top", type=int, default=25)
ap.add_argument("--link-exe", type=float, default=None, help="s per executable link if not logged")
ap.add_argument("--link-lib", type=float, default=0.2, help="s per static library if not logged")
ap.add_argument("--scale", nargs="*", default=[], help="area=factor: scale an area's compile CPU")
a = ap.parse_args()
scale = {k: float(v) for k, v in (s.split("=") for s in a.scale)}

text = open(f"{a.build_dir}/build.ninja").read().replace("$\n", "")
edges = []
for line in text.split("\n"):
    m = re.match(r"build (.*?)(?<!\$): (\S+)(.*)", line)
    if not m:
        continue
    outs = m.group(1).split("|")[0].split(); rule = m.group(2); rest = m.group(3); oo = []
    if "||" in rest:
        rest, o = rest.split("||", 1); oo = o.split()
    ins = rest.split("|")[0].split() + (rest.split("|")[1].split() if "|" in rest else [])
    edges.append(dict(outs=outs, rule=rule, ins=ins, oo=oo))

times = {}
for line in open(a.log):
    p = line.split()
    if len(p) >= 5 and re.fullmatch(r"[0-9.]+", p[0]) and re.fullmatch(r"[0-9.]+", p[1]):
        if float(p[0]) + float(p[1]) > 0.02:  # an interrupted step logs ~0
            times[p[4]] = float(p[0]) + float(p[1])

area = lambda out: out.split("/")[0]
is_compile = lambda r: r.startswith("CXX_COMPILER") or r.startswith("C_COMPILER")
is_link = lambda r: "LINKER" in r
by_area = collections.defaultdict(list)
for i, e in enumerate(edges):
    o = e["outs"][0]
    if o in times:
        by_area[area(o) if is_compile(e["rule"]) else "link"].append(times[o])
mean_all = statistics.mean(v for vs in by_area.values() for v in vs) if by_area else 10.0
mean = {k: statistics.mean(v) for k, v in by_area.items()}
exe_links = [times[e["outs"][0]] for e in edges
             if is_link(e["rule"]) and "STATIC" not in e["rule"] and e["outs"][0] in times]
link_exe = a.link_exe if a.link_exe is not None else (statistics.mean(exe_links) if exe_links else 1.5)

dur, cpu, guessed, measured = {}, collections.Counter(), collections.Counter(), collections.Counter()
for i, e in enumerate(edges):
    r, o = e["rule"], e["outs"][0]
    if is_compile(r):
        k = area(o)
        t = times.get(o)
        if t is None:
            t = mean.get(k, mean_all); guessed[k] += 1
        else:
            measured[k] += 1
        t *= scale.get(k, 1.0)
    elif is_link(r):
        k = "link"
        t = times.get(o)
        if t is None:
            t = a.link_lib if "STATIC" in r else link_exe; guessed[k] += 1
        else:
            measured[k] += 1
    else:
        dur[i] = 0.0; continue
    dur[i] = t; cpu[k] += t

prod = {o: i for i, e in enumerate(edges) for o in e["outs"]}
def target(rule):
    m = re.match(r"[A-Z_]+?__(.+)_[A-Za-z]+$", rule)
    return m.group(1) if m else None
tdeps, final = collections.defaultdict(set), {}
pre = "cmake_object_order_depends_target_"
for i, e in enumerate(edges):
    o = e["outs"][0]
    if o.startswith(pre):
        for d in e["ins"] + e["oo"]:
            if d.startswith(pre):
                tdeps[o[len(pre):]].add(d[len(pre):])
    if is_link(e["rule"]):
        final[target(e["rule"])] = i

def simulate(mode, cores):
    deps = collections.defaultdict(set)
    for i, e in enumerate(edges):
        deps[i] = {prod[d] for d in e["ins"] + e["oo"] if d in prod}
        if mode == "make" and is_compile(e["rule"]):
            deps[i] |= {final[d] for d in tdeps.get(target(e["rule"]), ()) if d in final}
    need, stack = set(), [prod["all"]]
    while stack:
        i = stack.pop()
        if i not in need:
            need.add(i); stack.extend(deps[i])
    indeg = {i: len(deps[i] & need) for i in need}
    users = collections.defaultdict(list)
    for i in need:
        for d in deps[i] & need:
            users[d].append(i)
    ready = [i for i in need if indeg[i] == 0]; heapq.heapify(ready)
    running, now, free = [], 0.0, cores
    def finish(i):
        for u in users[i]:
            indeg[u] -= 1
            if indeg[u] == 0:
                heapq.heappush(ready, u)
    while ready or running:
        while ready and free:
            i = heapq.heappop(ready)
            if dur[i] == 0.0:
                finish(i); continue
            heapq.heappush(running, (now + dur[i], i)); free -= 1
        if running:
            now, i = heapq.heappop(running); free += 1; finish(i)
    return now

print(f"steps measured: {dict(measured)}; given their area's mean: {dict(guessed)}")
print("mean CPU s per step:", {k: round(v, 1) for k, v in sorted(mean.items())})
total = sum(cpu.values())
print("CPU s by area:", {k: round(v) for k, v in sorted(cpu.items())},
      f"total {total:.0f} s = {total / 60:.1f} min")
for mode in ("make", "ninja"):
    w = simulate(mode, a.cores)
    print(f"{mode:5s} on {a.cores} idle cores: {w:.0f} s = {w / 60:.1f} min "
          f"(utilisation {100 * total / a.cores / w:.0f}%)")
print(f"slowest {a.top} measured steps (CPU s, output):")
for o, t in sorted(times.items(), key=lambda kv: -kv[1])[: a.top]:
    print(f"  {t:6.1f}  {o}")
