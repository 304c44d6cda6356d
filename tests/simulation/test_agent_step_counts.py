"""The operation count of one RK4 agent-step (``arith.AGENT_STEP``, printed by the
benchmark suite) against the lanes kernel's source (``simulation/engine/lanes.py``).

The helpers' own counts (``arith.FLOPS``) are checked against their source in
``tests/simulation/test_engine_kernels.py``; this checks how many times a step calls each helper
and the flops the kernel does outside them, by walking the kernel's syntax tree.
"""

from __future__ import annotations

import ast
import inspect
import textwrap
from collections import Counter

from beaconpursuit.simulation.engine import arith, lanes

# Names that hold record offsets, agent and lane indices or their float labels: arithmetic
# on them only (and on constants) is bookkeeping, shared by the 8 lanes, not an agent's flops.
_INDEX = {"i", "fi", "r", "q", "p", "pp", "g", "n", "m", "L", "_R", "_R0", "base", "lo", "hi"}


def _is_index(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return True
    if isinstance(node, ast.Name):
        return node.id in _INDEX or node.id.startswith("_")
    if isinstance(node, ast.BinOp):
        return _is_index(node.left) and _is_index(node.right)
    return False


def _source(fn) -> str:
    return textwrap.dedent(inspect.getsource(fn.py_func))


def _own(fn_or_source) -> tuple[int, Counter]:
    """Flops outside subscripts and helper calls (an fma two), and the calls, of a compiled
    function (or its source)."""
    src = fn_or_source if isinstance(fn_or_source, str) else _source(fn_or_source)
    tree = ast.parse(src)
    in_slice = {id(n) for s in ast.walk(tree) if isinstance(s, ast.Subscript)
                for n in ast.walk(s.slice)}  # fmt: skip
    flops, calls = 0, Counter()
    for node in ast.walk(tree):
        if id(node) in in_slice:
            continue
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            calls[node.func.id] += 1
            flops += 2 * (node.func.id == "fma")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub | ast.Mult):
            flops += not _is_index(node)
    return flops, calls


def test_the_step_is_three_stages_a_last_stage_and_the_tail():
    calls = _own(lanes.rk4_groups)[1]
    assert (calls["_stage"], calls["_stage_last"], calls["_guard_tail"]) == (3, 1, 1)


def test_agent_step_counts_match_the_lanes_kernel():
    k = lanes
    stage, stage_calls = _own(k._stage)
    last, last_calls = _own(k._stage_last)
    guard, guard_calls = _own(k._guard_agent)
    closer, _ = _own(k._closer)
    rate_calls = _own(k._rate)[1]
    trig_calls = _own(k._put_trig)[1]
    # the field: through _rate, once in each of the three stages and in the last
    assert rate_calls["agent_rate"] == 1
    rates = 3 * stage_calls["_rate"] + last_calls["_rate"]
    # stage 1's three acc = k updates are fmas of 1 and -0: copies, not counted
    law_own = 3 * stage - 3 * 2 + last
    turns = 3 * stage_calls["turn"]
    sincos = last_calls["_put_trig"] * trig_calls["sincos"]
    sweeps = last_calls["_guard_agent"] * guard_calls["sweep_min2"]
    guard_own = guard + guard_calls["_closer"] * closer
    want = arith.AGENT_STEP
    assert {"agent_rate": rates, "own": law_own} == want["law_rk4"]
    assert {"sincos": sincos, "turn": turns} == want["trig"]
    assert {"sweep_min2": sweeps, "own": guard_own} == want["guard"]


def test_the_totals():
    counts = arith.agent_step_counts()
    f = arith.FLOPS
    assert counts["law_rk4"] == 4 * f["agent_rate"]["flops"] + 33 == 209
    assert counts["guard"] == 2 * f["sweep_min2"]["flops"] + 13 == 51
    assert counts["flops"] == counts["law_rk4"] + counts["trig"] + counts["guard"] == 327
    assert (counts["sqrt"], counts["div"]) == (8, 4)


def test_the_counter_sees_a_flop_added_to_the_guard():
    """The check above can fail: one more subtraction in the guard's source is counted, and
    index arithmetic is not."""
    source = _source(lanes._guard_agent)
    more = source.replace("bx - x0, by - y0", "bx - x0 - x0, by - y0", 1)
    index = source.replace("fi - 1.0, fi,", "fi - 1.0 - 1.0, fi,", 1)
    assert more != source and index != source
    base = _own(source)[0]
    assert _own(more)[0] == base + 1
    assert _own(index)[0] == base
