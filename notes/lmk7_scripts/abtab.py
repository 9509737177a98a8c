import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
base = [r for r in rows if "base7" in r["tree"]]; new = [r for r in rows if "lmk7" in r["tree"]]
print("loads/times:", [(r["t"], round(r["load"], 1), "base" if "base7" in r["tree"] else "new") for r in rows])
print("| problem | N | |V| | solver | before CPU [ms/it] (runs) | after CPU [ms/it] (runs) | change | before wall | after wall |")
print("|---|---|---|---|---|---|---|---|---|")
for key in base[0]["ms"]:
    b = [r["ms"][key][0] for r in base]; a = [r["ms"][key][0] for r in new]
    bw = min(r["ms"][key][1] for r in base); aw = min(r["ms"][key][1] for r in new)
    pb, N, V = key.split("/")
    print(f"| {pb} | {N} | {V} | {base[0]['ms'][key][2]} | **{min(b):.2f}** ({', '.join(f'{x:.2f}' for x in b)}) | "
          f"**{min(a):.2f}** ({', '.join(f'{x:.2f}' for x in a)}) | {100*(min(a)/min(b)-1):+.0f} % | {bw:.2f} | {aw:.2f} |")
