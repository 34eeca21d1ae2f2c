#!/usr/bin/env python3
"""Checks in the firmware's disassembly that the per-cell path of a grid search calls no
soft-float double routine.

Usage: hotpath.py DISASSEMBLY ROOT... [--info ROOT...]  (DISASSEMBLY from
`arm-none-eabi-objdump -d -C --no-show-raw-insn`; each ROOT a function name, e.g.
lingo_firmware::bench::argmax_dense). Roots after --info are reported but do not fail the run.
A root may name alternatives, `A|B`: the first one present is checked (LLVM merges functions
whose code is identical, so a wrapper may exist only under its twin's name).

Method: from each root, follow the call graph (bl/blx and tail-call branches). A call made
from inside a loop of a function reached this way (a natural loop of its control-flow graph:
basic blocks from the branches, dominators, back edges) is per-cell: its callee and everything the callee calls run once per grid cell (or
search node). Calls outside loops are once-per-search; functions named in PREPARATION (the
documented per-component preparation: f32 since issue 14, with an f64 reduction for angles beyond 128 rad) are not searched for loops. The script
prints the per-cell functions and any double-precision routine among or below them, and exits 1
when there is one.
"""

import re
import sys

# Software double-precision routines (compiler-builtins and libm's f64 functions).
DOUBLE = re.compile(
    r"^(__aeabi_(d\w+|[uil]+2d|l2d|ul2d|f2d)|__\w+df[23]\b|compiler_builtins::float::\w+::__\w+df\d"
    r"|libm::math::(exp|log|log1p|expm1|pow|cos|sin|tan|atan|atan2|sqrt|rem_pio2|k_sin|k_cos)(::\w+)*$"
    r"|fmax$|fmin$)"
)
PREPARATION = re.compile(r"(::prepare$|Prepared(>)?::load$|Kernel(>)?::new$)")
# Paths that only run when a check fails (a bounds-check panic and its report): never per cell.
COLD = re.compile(r"^(core::panicking::|core::slice::index::\w*fail|__rustc::rust_begin_unwind|core::option::\w*failed)")
HEADER = re.compile(r"^([0-9a-f]+) <(.+)>:$")
INSN = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
TARGET = re.compile(r"\b([0-9a-f]+) <([^>+]+)(\+0x[0-9a-f]+)?>")


def parse(path):
    funcs = {}
    cur = None
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = HEADER.match(line)
            if m:
                cur = m.group(2)
                funcs[cur] = []
                continue
            m = INSN.match(line)
            if m and cur is not None:
                funcs[cur].append((int(m.group(1), 16), m.group(2), m.group(3)))
    return funcs


CONDS = ("eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le")


def branch_kind(mn, ops):
    """'call', 'jump' (no fall-through), 'cond' (may fall through), 'ret', 'table' or None."""
    base = mn.split(".")[0]
    if base in ("bl", "blx"):
        return "call"
    if base in ("cbz", "cbnz") or (base.startswith("b") and base[1:] in CONDS):
        return "cond"
    if base == "b":
        return "jump"
    if base in ("tbb", "tbh"):
        return "table"
    if base == "bx" or base == "udf" or (base.startswith(("pop", "ldm")) and "pc" in ops) or (base == "ldr" and ops.startswith("pc")):
        return "ret"
    return None


def analyse(funcs, name):
    """(calls, loops, notes): calls as (address, callee, in_loop), from the function's control
    flow graph, where a call is in a loop when its block belongs to a natural loop (the blocks
    that reach a back edge's source without passing its header, which dominates it)."""
    insns = funcs.get(name, [])
    notes = set()
    if not insns:
        return [], False, notes
    addrs = [a for a, _, _ in insns]
    index = {a: i for i, a in enumerate(addrs)}
    leaders, succ_of = {addrs[0]}, {}
    parsed = []
    for i, (addr, mn, ops) in enumerate(insns):
        kind = branch_kind(mn, ops)
        t = TARGET.search(ops) if kind in ("call", "jump", "cond") else None
        target = (int(t.group(1), 16), t.group(2)) if t else None
        parsed.append((addr, kind, target))
        if kind in ("jump", "cond", "ret", "table") and i + 1 < len(insns):
            leaders.add(addrs[i + 1])
        if kind in ("jump", "cond") and target and target[1] == name and target[0] in index:
            leaders.add(target[0])
        if kind == "table":
            notes.add("a jump table (tbb/tbh) whose targets were not followed")
        if kind == "call" and not target:
            notes.add("an indirect call that was not followed")
    order = sorted(leaders)
    block_of = {}
    b = -1
    for addr in addrs:
        if addr in leaders:
            b = order.index(addr)
        block_of[addr] = b
    succs = {k: set() for k in range(len(order))}
    calls = []
    for i, (addr, kind, target) in enumerate(parsed):
        blk = block_of[addr]
        nxt = block_of[addrs[i + 1]] if i + 1 < len(addrs) else None
        local = target is not None and target[1] == name and target[0] in index
        if kind == "call" and target and not COLD.match(target[1]):
            calls.append((addr, target[1]))
        if kind in ("jump", "cond") and target and not local and not COLD.match(target[1]):
            calls.append((addr, target[1]))  # a tail call
        if local and kind in ("jump", "cond"):
            succs[blk].add(block_of[target[0]])
        ends_block = nxt is not None and nxt != blk
        if nxt is not None and kind not in ("jump", "ret", "table") and (ends_block or kind == "cond"):
            succs[blk].add(nxt)
    # Dominators (iterative), then natural loops of the back edges.
    # Only blocks reachable from the entry count (literal pools and code after calls that never
    # return have no predecessor and would break the dominator sets).
    n = len(order)
    reach, todo = set(), [0]
    while todo:
        x = todo.pop()
        if x not in reach:
            reach.add(x)
            todo.extend(succs[x])
    preds = {k: set() for k in range(n)}
    for u in reach:
        for v in succs[u]:
            preds[v].add(u)
    dom = [set(reach) for _ in range(n)]
    dom[0] = {0}
    changed = True
    while changed:
        changed = False
        for v in sorted(reach - {0}):
            new = set(reach)
            for p in preds[v]:
                new &= dom[p]
            new |= {v}
            if new != dom[v]:
                dom[v], changed = new, True
    in_loop = set()
    for u in reach:
        for h in succs[u]:
            if h in dom[u]:
                body, todo = {h}, [u]
                while todo:
                    x = todo.pop()
                    if x not in body:
                        body.add(x)
                        todo.extend(preds[x])
                in_loop |= body
    return [(a, c, block_of[a] in in_loop) for a, c in calls], bool(in_loop), notes


def closure(funcs, start):
    seen, todo = set(), list(start)
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(c for _, c, _ in analyse(funcs, f)[0])
    return seen


SELF_TEST = """
00000100 <root>:
 100:	push	{r7, lr}
 102:	bl	200 <prep>
 106:	bl	300 <cell>
 10a:	subs	r0, #1
 10c:	bne.n	106 <root+0x6>
 10e:	bl	400 <__aeabi_dmul>
 112:	pop	{r7, pc}
 114:	.word	0x00000000

00000200 <prep>:
 200:	bl	400 <__aeabi_dmul>
 204:	bx	lr

00000300 <cell>:
 300:	b.w	500 <__aeabi_dadd>

00000400 <__aeabi_dmul>:
 400:	bx	lr

00000500 <__aeabi_dadd>:
 500:	bx	lr
"""


def self_test():
    """The check must see a double routine reached from a loop through a call and a tail call,
    and must not count the once-per-search calls before and after the loop."""
    import tempfile

    global PREPARATION
    saved, PREPARATION = PREPARATION, re.compile(r"^prep$")
    try:
        with tempfile.NamedTemporaryFile("w", suffix=".dis", delete=False) as f:
            f.write(SELF_TEST)
        funcs = parse(f.name)
        calls, has_loops, _ = analyse(funcs, "root")
        looped = {c for _, c, in_loop in calls if in_loop}
        assert has_loops and looped == {"cell"}, (has_loops, calls)
        assert closure(funcs, looped) == {"cell", "__aeabi_dadd"}
    finally:
        PREPARATION = saved
    print("hotpath self-test: a per-cell double call is found, once-per-search calls are not")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    funcs = parse(sys.argv[1])
    bad = False
    roots = sys.argv[2:]
    info = roots[roots.index("--info") + 1 :] if "--info" in roots else []
    roots = [r for r in roots if r != "--info"]
    checked = set()
    for wanted in roots:
        present = [r for r in wanted.split("|") if r in funcs]
        if not present:
            print(f"hotpath: {wanted}: no such function in the disassembly", file=sys.stderr)
            return 2
        root = present[0]
        if root != wanted.split("|")[0]:
            print(f"{wanted.split('|')[0]}: not in the image; its code is identical to {root} (merged)")
        if root in checked:
            continue
        checked.add(root)
        # Once-per-search functions: reachable from the root through calls outside loops.
        once, todo, per_cell_entries, notes = set(), [root], set(), set()
        while todo:
            f = todo.pop()
            if f in once or DOUBLE.match(f):
                continue
            once.add(f)
            if PREPARATION.search(f):
                continue
            calls, has_loops, found = analyse(funcs, f)
            for _, callee, looped in calls:
                if looped:
                    per_cell_entries.add(callee)
                else:
                    todo.append(callee)
            if has_loops:
                notes |= {f"{f}: {x}" for x in found}
        per_cell = closure(funcs, per_cell_entries)
        doubles = sorted(f for f in per_cell if DOUBLE.match(f) and not f.startswith("compiler_builtins::"))
        prep = sorted(
            f
            for f in closure(funcs, [f for f in once if PREPARATION.search(f)])
            if DOUBLE.match(f) and not f.startswith("compiler_builtins::")
        )
        shown = sorted(f for f in per_cell if not f.startswith("__aeabi_mem") and not f.startswith("compiler_builtins::mem"))
        print(f"{root}:")
        print(f"  per-cell functions: {', '.join(shown) if shown else '(all inlined into the loops)'}")
        print(f"  per-cell soft-float double routines: {', '.join(doubles) if doubles else 'none'}")
        print(f"  once-per-search preparation uses: {', '.join(prep) if prep else 'none'}")
        for note in sorted(notes):
            print(f"  note: {note}")
        if wanted not in info:
            bad |= bool(doubles)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
