import sys, re
def load(p):
    rows = {}
    for line in open(p):
        if not line.startswith("| ") or line.startswith("| row") : continue
        c = [x.strip() for x in line.strip().strip("|").split("|")]
        rows[c[0]] = c
    return rows
a, b = load(sys.argv[1]), load(sys.argv[2])
print("| row | route CPU old -> new [s] | Voss fit old -> new: distance (CPU s) | chosen old -> new | distance old -> new | N old -> new | verdict old -> new | E_max old -> new | verdict |")
print("|---|---|---|---|---|---|---|---|---|")
for k in a:
    x, y = a[k], b[k]
    def dist(c): return float(c[10])
    same = x[9] == y[9] and x[10] == y[10]
    worse = dist(y) > dist(x) * (1 + 1e-6)
    v = "same" if same else ("**worse**" if worse else "better")
    print(f"| {k} | {x[1]} -> {y[1]} | {x[5]} -> {y[5]} | {x[9]} -> {y[9]} | {x[10]} -> {y[10]} | {x[11]} -> {y[11]} | {x[12]} -> {y[12]} | {x[13]} -> {y[13]} | {v} |")
