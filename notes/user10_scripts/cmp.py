import json, sys, math
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
def diff(x, y, p):
    if type(x) != type(y): return [f"{p}: {x!r} != {y!r}"]
    if isinstance(x, dict):
        out = [f"{p}/{k}: only in one" for k in set(x) ^ set(y)]
        for k in sorted(set(x) & set(y)): out += diff(x[k], y[k], f"{p}/{k}")
        return out
    if isinstance(x, list):
        if len(x) != len(y): return [f"{p}: len {len(x)} != {len(y)}"]
        out = []
        for i, (u, v) in enumerate(zip(x, y)): out += diff(u, v, f"{p}[{i}]")
        return out
    if isinstance(x, float) and math.isnan(x) and math.isnan(y): return []
    return [] if x == y else [f"{p}: {x!r} != {y!r}"]
n = 0
for k in sorted(set(a) | set(b)):
    if k not in a or k not in b: print("only in one:", k); n += 1; continue
    d = diff(a[k], b[k], k)
    if d: n += 1; print("\n".join(d[:10]))
print(f"{len(a)} / {len(b)} cases, {n} differ")
