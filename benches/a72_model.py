#!/usr/bin/env python3
"""Turns two qemu-aarch64 instruction traces of the A72 probe (K and 2K
kernel passes) into a time estimate for one Cortex-A72 core. Used by
benches/a72_estimate.sh; the method, step by step:

1. Per-PC execution counts of both runs (qemu ``-singlestep -d nochain,exec``
   prints one ``Trace`` line per executed guest instruction). Their
   difference is K passes over the frames with start-up, file reading and
   priming cancelled; divided by K x frames it is per frame.
2. Innermost loops are found in the probe's own disassembly (a backward
   branch and the instructions from its target up to it, with no other
   backward branch inside; of loops sharing instructions only the hottest
   is kept). Each loop's iterations per frame is the count of its
   back-edge branch.
3. Each loop that executes at least ``--min-share`` of the instructions is
   given to ``llvm-mca -mcpu=cortex-a72`` (LLVM's scheduling model for the
   A72), 200 iterations; its cycles per iteration are the simulated total
   cycles / 200, which include dependencies carried by registers across
   iterations. mca assumes every load hits L1, branches are predicted, and
   memory carries no dependencies (a histogram's store-then-load of the same
   bin is not modelled): a lower bound for those loops.
4. All other instructions are charged at an IPC from ``--ipc-rest``
   (default 0.5 to 1.2: an assumption, the A72 decodes 3 per cycle; branchy
   scalar code runs well below that).
5. Compute time = cycles / GHz. The stripe's bytes also have to come in from
   DRAM (a camera frame is not in any cache): memory time = stripe bytes /
   bandwidth, with ``--dram-gbps`` (default 2 to 5 GB/s for one A72 core
   streaming from a Pi 4's LPDDR4: an assumption to check on a real Pi with
   ``laserline bench``). Compute and memory overlap partly (hardware
   prefetch), so the range printed is [max(compute_lo, memory_lo),
   compute_hi + memory_hi].

Prints one JSON object. Stdlib only.

    a72_model.py count FIFO OUT        # count a trace's PCs
    a72_model.py --binary B --counts-k A --counts-2k B --k K --frames N --stripe-bytes S
"""
import argparse
import collections
import json
import re
import subprocess
import sys

BRANCH_AARCH64 = re.compile(r'^(b\.\w+|b|cbnz|cbz|tbnz|tbz)\s+(?:.*?,\s*)?(?:#?0x)?([0-9a-f]+)\s*<')
# x86-64 (objdump's AT&T syntax): jumps to a direct address.
BRANCH_X86 = re.compile(r'^(j\w+)\s+([0-9a-f]+)\s*<')
BRANCH = BRANCH_AARCH64
TRIPLE, CPU = 'aarch64', 'cortex-a72'
# objdump's comments: `//` in aarch64 (where `#` marks an immediate), `#`
# in x86-64's AT&T syntax.
COMMENT = r'\s*//.*$'
TRACE = re.compile(rb'\[[0-9a-f]+/([0-9a-f]+)/')


def count_trace(trace, out):
    """Reads a qemu exec trace (a FIFO: nothing is stored) and writes
    ``pc count`` lines."""
    c = collections.Counter()
    with open(trace, 'rb') as f:
        for line in f:
            m = TRACE.search(line)
            if m:
                c[m.group(1)] += 1
    with open(out, 'w') as f:
        for pc, n in c.items():
            f.write(f'{pc.decode()} {n}\n')


def counts(path, base):
    c = {}
    with open(path) as f:
        for line in f:
            pc, n = line.split()
            c[int(pc, 16) - base] = int(n)
    return c


def disassemble(objdump, binary):
    out = subprocess.run([objdump, '-d', '--no-show-raw-insn', binary],
                         capture_output=True, text=True, check=True).stdout
    ins, func, funcs = [], None, {}
    for line in out.splitlines():
        m = re.match(r'^([0-9a-f]+) <(.*)>:$', line)
        if m:
            func = m.group(2)
            continue
        m = re.match(r'^\s+([0-9a-f]+):\s+(.*)$', line)
        if m and func:
            a = int(m.group(1), 16)
            t = re.sub(COMMENT, '', m.group(2)).strip()
            ins.append((a, t))
            funcs[a] = func
    return ins, funcs


def demangle(names):
    try:
        r = subprocess.run(['rustfilt'], input='\n'.join(names), capture_output=True, text=True)
        if r.returncode == 0:
            return r.stdout.splitlines()
    except OSError:
        pass
    try:
        r = subprocess.run(['c++filt'], input='\n'.join(names), capture_output=True, text=True)
        return [re.sub(r'::h[0-9a-f]{16}$', '', x) for x in r.stdout.splitlines()]
    except OSError:
        return names


def loops(ins, funcs):
    index = {a: i for i, (a, _) in enumerate(ins)}
    back = []
    for i, (a, t) in enumerate(ins):
        m = BRANCH.match(t)
        if not m:
            continue
        target = int(m.group(2), 16)
        if target < a and target in index and funcs.get(target) == funcs.get(a):
            back.append((index[target], i))
    inner = []
    for s, e in back:
        if not any(s <= s2 and e2 < e or s < s2 and e2 <= e for s2, e2 in back if (s2, e2) != (s, e)):
            inner.append((s, e))
    return inner


def mca_cycles(mca, body):
    lines = ['.Lloop:']
    for _, t in body[:-1]:
        m = BRANCH.match(t)
        # An inner forward branch: kept as an instruction to a local label.
        lines.append(re.sub(r'(?:#?0x)?[0-9a-f]+\s*<[^>]*>', '.Lloop', t) if m else t)
    last = body[-1][1]
    lines.append(re.sub(r'(?:#?0x)?[0-9a-f]+\s*<[^>]*>', '.Lloop', last))
    src = '\n'.join(lines) + '\n'
    r = subprocess.run([mca, f'-mtriple={TRIPLE}', f'-mcpu={CPU}', '-iterations=200'],
                       input=src, capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip().splitlines()[:2]
    m = re.search(r'Total Cycles:\s+(\d+)', r.stdout)
    return (int(m.group(1)) / 200.0 if m else None), None


def main():
    if len(sys.argv) == 4 and sys.argv[1] == 'count':
        return count_trace(sys.argv[2], sys.argv[3])
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--binary', required=True)
    ap.add_argument('--counts-k', required=True, help='pc counts of the K run')
    ap.add_argument('--counts-2k', required=True, help='pc counts of the 2K run')
    ap.add_argument('--k', type=int, required=True)
    ap.add_argument('--frames', type=int, required=True)
    ap.add_argument('--stripe-bytes', type=int, required=True)
    ap.add_argument('--base', type=lambda s: int(s, 0), default=0x5500000000)
    ap.add_argument('--arch', choices=['aarch64', 'x86_64'], default='aarch64',
                    help='x86_64: the same method for an x86-64 build under qemu-x86_64, '
                         'to check it against a machine that can be timed (benches/model_check.sh)')
    ap.add_argument('--cpu', default='cortex-a72', help="llvm-mca's -mcpu")
    ap.add_argument('--objdump', default='aarch64-linux-gnu-objdump')
    ap.add_argument('--mca', default='llvm-mca')
    ap.add_argument('--min-share', type=float, default=0.01)
    ap.add_argument('--ipc-rest', default='0.5:1.2')
    ap.add_argument('--dram-gbps', default='2:5')
    ap.add_argument('--ghz', type=float, default=1.5)
    a = ap.parse_args()
    global BRANCH, TRIPLE, CPU, COMMENT
    if a.arch == 'x86_64':
        BRANCH, TRIPLE, CPU, COMMENT = BRANCH_X86, 'x86_64', a.cpu, r'\s*#.*$'
    else:
        BRANCH, TRIPLE, CPU = BRANCH_AARCH64, 'aarch64', a.cpu
    ck, c2k = counts(a.counts_k, a.base), counts(a.counts_2k, a.base)
    n = a.k * a.frames
    per = {pc: (c2k[pc] - ck.get(pc, 0)) / n for pc in c2k}
    per = {pc: v for pc, v in per.items() if v > 0}
    total = sum(per.values())
    inside_binary = sum(v for pc, v in per.items() if 0 <= pc < 0x10000000)
    ins, funcs = disassemble(a.objdump, a.binary)
    cand = []
    for s, e in loops(ins, funcs):
        body = ins[s:e + 1]
        cand.append((sum(per.get(x, 0) for x, _ in body), body))
    cand.sort(key=lambda x: -x[0])
    # Loops the compiler rotated can share blocks: each instruction belongs
    # to the hottest loop that holds it; a loop overlapping one already
    # taken is left to the rest.
    found, claimed = [], set()
    for executed, body in cand:
        pcs = {x for x, _ in body}
        if executed < a.min_share * total or pcs & claimed:
            continue
        claimed |= pcs
        found.append((executed, body))
    names = demangle([funcs[b[0][0]] for _, b in found])
    covered, cyc_loops, rows = 0.0, 0.0, []
    for (executed, body), name in zip(found, names):
        iters = per.get(body[-1][0], 0)
        cpi, err = mca_cycles(a.mca, body)
        row = {'function': name[:90], 'address': hex(body[0][0]), 'insns': len(body),
               'iterations_per_frame': round(iters), 'insns_per_frame': round(executed),
               'share': round(executed / total, 3),
               'mca_cycles_per_iteration': cpi}
        if cpi is None:
            row['mca_error'] = err
        else:
            covered += executed
            cyc_loops += iters * cpi
        rows.append(row)
    lo_ipc, hi_ipc = (float(x) for x in a.ipc_rest.split(':'))
    lo_bw, hi_bw = (float(x) for x in a.dram_gbps.split(':'))
    rest = total - covered
    cyc_lo, cyc_hi = cyc_loops + rest / hi_ipc, cyc_loops + rest / lo_ipc
    us = lambda cycles: cycles / (a.ghz * 1e3)
    mem_lo, mem_hi = a.stripe_bytes / (hi_bw * 1e3), a.stripe_bytes / (lo_bw * 1e3)
    comp_lo, comp_hi = us(cyc_lo), us(cyc_hi)
    est = [max(comp_lo, mem_lo), comp_hi + mem_hi]
    print(json.dumps({
        'arch': a.arch,
        'mca_cpu': a.cpu,
        'aarch64_insns_per_frame' if a.arch == 'aarch64' else 'insns_per_frame': round(total),
        'insns_inside_probe_binary': round(inside_binary),
        'loops_modelled': rows,
        'insns_in_modelled_loops': round(covered),
        'loop_cycles_per_frame': round(cyc_loops),
        'rest_ipc_assumed': [lo_ipc, hi_ipc],
        'compute_us': [round(comp_lo, 1), round(comp_hi, 1)],
        'stripe_bytes': a.stripe_bytes,
        'dram_gbps_assumed': [lo_bw, hi_bw],
        'memory_us': [round(mem_lo, 1), round(mem_hi, 1)],
        'ghz': a.ghz,
        'a72_us_per_frame': [round(est[0], 1), round(est[1], 1)],
        'share_of_33ms_at_30fps': [round(est[0] / 33333, 4), round(est[1] / 33333, 4)],
    }, indent=1))


if __name__ == '__main__':
    sys.exit(main())
