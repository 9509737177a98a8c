import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
for k in a:
    x, y = a[k], b[k]
    same = all(x.get(f) == y.get(f) for f in ("chosen", "distance", "verdict", "N"))
    farther = (x.get("distance") and y.get("distance") and float(y["distance"]) > float(x["distance"]))
    cd = {c: (x["cands"][c][:2], y["cands"][c][:2]) for c in x.get("cands", {}) if x["cands"][c][:2] != y["cands"][c][:2]}
    print(f"{k}: {x.get('chosen')}/{y.get('chosen')} {x.get('distance')}/{y.get('distance')} {x.get('verdict')}/{y.get('verdict')} N {x.get('N')}/{y.get('N')} cpu {x['cpu']:.1f}/{y['cpu']:.1f} {'SAME' if same else ('FARTHER' if farther else 'DIFF')} | {cd}")
