import re, sys
def tables(path):
    fix = lambda l: l.replace("|V|", "nV").replace("|F|", "nF").replace(" | round", " ; round")
    out, cur = [], None
    for line in map(fix, open(path)):
        if line.startswith("| row"):
            cur = {"head": [c.strip() for c in line.strip().strip("|").split("|")], "rows": {}}; out.append(cur)
        elif line.startswith("|---"):
            continue
        elif line.startswith("|") and cur is not None:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            cur["rows"][cells[0]] = cells
        else:
            cur = None if not line.strip() == "" else cur
    return out
timing = re.compile(r"T \[s\]|CPU|wall|share|ratio|paper T")
strip = re.compile(r"\(?\d+\.\d+ s CPU(, \d+\.\d+ s wall)?\)?")
a, b = tables(sys.argv[1]), tables(sys.argv[2])
for ta, tb in zip(a, b):
    keep = [i for i, h in enumerate(ta["head"]) if not timing.search(h)]
    nd = 0
    for row, ca in ta["rows"].items():
        cb = tb["rows"].get(row)
        if cb is None:
            print("missing", row); continue
        for i in keep:
            x, y = strip.sub("", ca[i]), strip.sub("", cb[i])
            if x != y:
                nd += 1; print(f"{row} [{ta['head'][i]}]: {x[:150]}  ->  {y[:150]}")
    print(f"table ({len(ta['rows'])} rows, {len(keep)} of {len(ta['head'])} columns compared): {nd} differences")
