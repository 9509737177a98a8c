"""Time each top-level statement of chosen functions (ast-instrumented copies, process_time)."""
import ast, inspect, textwrap, time, collections, sys
ACC = collections.defaultdict(float)
def instrument(mod, name):
    f = getattr(mod, name)
    src = textwrap.dedent(inspect.getsource(f))
    tree = ast.parse(src)
    fn = tree.body[0]
    new = []
    for st in fn.body:
        ln = st.lineno + f.__code__.co_firstlineno - 1
        seg = ast.get_source_segment(src, st).split("\n")[0][:70]
        key = f"{name}:{ln} {seg}"
        pre = ast.parse("__t0 = __pt()").body[0]
        post = ast.parse(f"__ACC[{key!r}] += __pt() - __t0").body[0]
        if isinstance(st, ast.Return):
            # evaluate return value first
            asg = ast.parse("__rv = 0").body[0]; asg.value = st.value
            new += [pre, asg, post, ast.parse("return __rv").body[0]]
        else:
            new += [pre, st, post]
    fn.body = new
    ast.fix_missing_locations(tree)
    g = dict(mod.__dict__); g["__pt"] = time.process_time; g["__ACC"] = ACC
    exec(compile(tree, mod.__file__, "exec"), g)
    setattr(mod, name, g[name])
    import numeric.voss_refine as vr
    if getattr(vr, name, None) is f: setattr(vr, name, g[name])
def report(n=40, calls=1):
    for k, v in sorted(ACC.items(), key=lambda kv: -kv[1])[:n]:
        print(f"{1e3*v/calls:8.3f} ms  {k}")
