"""The module graph of the Rust crates (issue 15): no import cycle between the modules (files) of
modal-core or modal-cli, no modal-core module importing one of a higher layer, and the graph
written in modal-core's crate docs is the graph as it is.

Edges are read from the code (comments and doc text stripped): every `crate::a::b` and
`super::a` path, `use` groups included, resolved to the file that defines the item; a name
that a module re-exports (`pub use child::Name`) is followed to the child's file. A module
declaring or re-exporting its own children is not an edge (that is what a parent does)."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
CORE = ROOT / "crates" / "modal-core" / "src"
CLI = ROOT / "crates" / "modal-cli" / "src"

# modal-core's layers, lowest first: a module may use only modules of a lower layer
# (and its own). `error` (the error vocabulary) and `cancel` use nothing; the controller step is
# the modal-runtime crate, outside this graph.
LAYERS = [["error", "cancel"], ["memory", "linalg"], ["model"], ["structures"], ["io"], ["plant"], ["analysis"], ["sim"], ["design"], ["export"]]
RANK = {m: i for i, layer in enumerate(LAYERS) for m in layer}


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    # String literals may hold `crate::` text; a `\` may end a line inside one.
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text, flags=re.S)
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def modules(src):
    """file -> module path (tuple); lib.rs/main.rs is ()."""
    out = {}
    for f in src.rglob("*.rs"):
        rel = f.relative_to(src).with_suffix("").parts
        if rel[-1] in ("mod", "lib", "main"):
            rel = rel[:-1]
        out[f] = tuple(rel)
    return out


def expand_use_groups(code):
    """`a::{b, c::{d, e}}` -> ['a::b', 'a::c::d', 'a::c::e'] for every brace group."""
    paths = []

    def walk(prefix, body):
        depth, start, parts = 0, 0, []
        for i, ch in enumerate(body):
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            elif ch == "," and depth == 0:
                parts.append(body[start:i])
                start = i + 1
        parts.append(body[start:])
        for p in parts:
            p = p.strip()
            if not p:
                continue
            m = re.match(r"^([\w:]*?)(?:::)?\{(.*)\}$", p, flags=re.S)
            if m:
                walk(prefix + m.group(1) + "::" if m.group(1) else prefix, m.group(2))
            else:
                paths.append(prefix + p.split(" as ")[0].strip())

    for m in re.finditer(r"\buse\s+([^;]+);", code):
        walk("", m.group(1))
    return paths


def graph(src):
    mods = modules(src)
    by_path = {p: f for f, p in mods.items()}
    codes = {f: strip_comments(f.read_text()) for f in mods}
    # Names a module re-exports from its children: (module, name) -> child module path.
    reexports = {}
    for f, p in mods.items():
        for path in expand_use_groups(codes[f]):
            parts = path.split("::")
            if parts[0] in ("crate", "super", "self"):
                continue
            child = p + (parts[0],)
            if child in by_path:
                reexports[(p, parts[-1])] = resolve(by_path, child + tuple(parts[1:]), reexports) or child

    def target(f, raw):
        parts = raw.split("::")
        base = mods[f]
        if parts[0] == "crate":
            base, parts = (), parts[1:]
        elif parts[0] == "self":
            parts = parts[1:]
        else:
            # `super` is relative to the module; a non-mod file's module is its own path.
            while parts and parts[0] == "super":
                base, parts = base[:-1], parts[1:]
        return resolve(by_path, base + tuple(parts), reexports)

    edges = set()
    for f in mods:
        code = codes[f]
        raws = set(re.findall(r"\b(?:crate|super)(?:::\w+)+", code))
        raws |= {p for p in expand_use_groups(code) if p.split("::")[0] in ("crate", "super", "self")}
        for raw in raws:
            t = target(f, raw)
            if t is None or t == mods[f]:
                continue
            if t[: len(mods[f])] == mods[f]:
                continue  # a parent declaring or re-exporting its children
            edges.add((mods[f], t))
    return edges


def resolve(by_path, parts, reexports):
    """The longest module prefix of `parts`, following one re-exported name into the child."""
    for k in range(len(parts), -1, -1):
        mod = tuple(parts[:k])
        if mod in by_path:
            if k < len(parts) and (mod, parts[k]) in reexports:
                return reexports[(mod, parts[k])]
            return mod
    return None


def cycles(edges):
    adj = {}
    for a, b in edges:
        adj.setdefault(a, set()).add(b)
    index, low, stack, on, out, n = {}, {}, [], set(), [], [0]

    def strong(v):
        index[v] = low[v] = n[0]
        n[0] += 1
        stack.append(v)
        on.add(v)
        for w in adj.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted("::".join(c) for c in comp))

    for v in list(adj):
        if v not in index:
            strong(v)
    return out


def top_level(edges):
    return {(a[0], b[0]) for a, b in edges if a and b and a[0] != b[0]}


def test_the_reader_sees_a_cycle_and_a_reexport(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "lib.rs").write_text("pub mod a;\npub mod b;\n")
    (tmp_path / "a" / "mod.rs").write_text("mod inner;\npub use inner::Thing;\n")
    (tmp_path / "a" / "inner.rs").write_text("use crate::b::f; // crate::c is a comment\npub struct Thing;\n")
    (tmp_path / "b.rs").write_text("use crate::{a::Thing, x};\npub fn f() {}\n")
    e = graph(tmp_path)
    assert (("b",), ("a", "inner")) in e and (("a", "inner"), ("b",)) in e
    assert cycles(e) == [["a::inner", "b"]]


def test_modal_core_has_no_module_cycle():
    assert cycles(graph(CORE)) == []


def test_modal_cli_has_no_module_cycle():
    assert cycles(graph(CLI)) == []


def test_modal_core_layers_go_one_way():
    assert set(RANK) == {p[0] for p in modules(CORE).values() if p}, "every top-level module has a layer"
    up = sorted(f"{a} -> {b}" for a, b in top_level(graph(CORE)) if RANK[b] >= RANK[a])
    assert up == []


def test_the_crate_docs_show_the_graph_as_it_is():
    docs = (CORE / "lib.rs").read_text()
    m = re.search(r"//! ## Module graph\n(.*?)(?:\n//! ##|\n[^/])", docs, flags=re.S)
    assert m, "modal-core's lib.rs has a `## Module graph` section"
    written = set()
    for line in m.group(1).splitlines():
        g = re.match(r"//!\s*\|\s*`(\w+)`\s*\|\s*([^|]*?)\s*\|", line)
        if g:
            written |= {(g.group(1), u) for u in re.findall(r"`(\w+)`", g.group(2))}
    assert written == top_level(graph(CORE))
