"""Diagrams drawn from the code (diagrams.drawing): the DOT text is parsed back (pydot) and
every block, port and connection of the flattened diagram must appear in it exactly once, for
the Section 7 loop, the Panda, a diagram with FMU blocks and one with an algebraic loop; the
loop's own DOT (``err.dot``) and its highlight; Graphviz missing; depth; the Jupyter display."""

from __future__ import annotations

import re
import shutil
from collections import Counter

import pydot
import pytest
from fmu_fixtures import c_fmu, pythonfmu_fmu

from blocks import Constant, Gain, Sum, UnitDelay
from diagrams import Diagram
from diagrams.drawing import GraphvizNotFoundError, loop_dot
from diagrams.errors import AlgebraicLoopError

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning:pydot")  # pyparsing API
needs_dot = pytest.mark.skipif(shutil.which("dot") is None,
                               reason="Graphviz's dot is not installed (.ci/run installs it)")


def _walk(graph, what):
    yield from getattr(graph, f"get_{what}")()
    for sub in graph.get_subgraphs():
        yield from _walk(sub, what)


def _unq(name: str) -> str:
    return name.strip('"')


def parsed(text: str) -> dict:
    """Block nodes with their ports, connections as (src, dst) "block.port" pairs, clusters."""
    (graph,) = pydot.graph_from_dot_data(text)
    blocks: Counter = Counter()
    ports: dict[str, Counter] = {}
    for node in _walk(graph, "nodes"):
        if _unq(node.get("class") or "") != "block":
            continue
        name = _unq(node.get_name())
        blocks[name] += 1
        ports[name] = Counter(re.findall(r'PORT="([io]_[^"]+)"', node.get("label")))
    edges: Counter = Counter()
    hot = set()
    for edge in _walk(graph, "edges"):
        if _unq(edge.get("class") or "") != "connection":
            continue
        (sn, sp, _), (dn, dp, _) = ([_unq(x) for x in e.split(":")]
                                    for e in (edge.get_source(), edge.get_destination()))
        pair = (f"{sn}.{sp[2:]}", f"{dn}.{dp[2:]}")
        edges[pair] += 1
        if _unq(edge.get("color") or "") == "#cc0000":
            hot.add(pair)
    clusters = [_unq(s.get_name()) for s in _walk(graph, "subgraphs")]
    return {"blocks": blocks, "ports": ports, "edges": edges, "hot": hot, "clusters": clusters,
            "labels": {_unq(n.get_name()): n.get("label") or "" for n in _walk(graph, "nodes")}}


def assert_complete(d: Diagram) -> dict:
    """Every leaf block, port and flattened connection of ``d`` exactly once in its DOT."""
    flat = d.flatten()
    got = parsed(d.to_dot())
    assert got["blocks"] == Counter(list(flat.blocks))
    for name, blk in flat.blocks.items():
        want = Counter([f"i_{p.name}" for p in blk.inputs] + [f"o_{p.name}" for p in blk.outputs])
        assert got["ports"][name] == want, name
    assert got["edges"] == Counter((str(s), str(t)) for t, s in flat.drivers.items())
    return got


@pytest.fixture(scope="module")
def section7():
    from diagrams.cases.section7 import build_section7

    return build_section7().diagram


def test_section7_every_block_port_and_connection_exactly_once(section7):
    got = assert_complete(section7)
    assert {"cluster_pca", "cluster_rrs", "cluster_saa", "cluster_legend"} <= set(
        got["clusters"])
    law = got["labels"]["pca.law"]
    assert "PCASwitchingLaw" in law and "T = 0.5 ms" in law and "p_star_dot [3] m/s" in law
    robot = got["labels"]["robot"]
    assert "continuous" in robot and "tau [6] N m" in robot
    assert "→ tau [6] N m" in got["labels"]["jc"]  # direct feedthrough marked
    assert "→ q [6]" not in robot  # the plant's outputs depend on its state only
    assert section7.to_dot() == section7.to_dot()  # deterministic


def test_rate_groups_have_their_own_colours(section7):
    got = parsed(section7.to_dot())
    fill = {n: re.search(r'BGCOLOR="([^"]+)"', lab).group(1) for n, lab in got["labels"].items()
            if n in got["blocks"]}
    assert fill["robot"] == fill["jc"] != fill["kin"]  # continuous; T_s
    assert fill["hold"] == fill["sensor_q"] not in (fill["kin"], fill["robot"])  # T_R
    assert len(set(fill.values())) == 3


def test_the_panda_every_block_port_and_connection_exactly_once():
    from diagrams.cases.panda import build_panda

    assert_complete(build_panda().diagram)


def test_depth_collapses_sub_diagrams_to_their_exposed_ports(section7):
    got = parsed(section7.to_dot(depth=0))
    assert {"pca", "rrs", "saa"} <= set(got["blocks"])
    assert not any(n.startswith("pca.") for n in got["blocks"])
    assert got["ports"]["saa"] == Counter(
        ["i_pd_dot", "i_qd_d"] + [f"o_{n}" for n in section7.blocks["saa"].output_exports])
    assert got["edges"][("saa.lam_dot", "lam.lam_dot")] == 1
    assert max(got["edges"].values()) == 1
    with pytest.raises(ValueError, match="depth"):
        section7.to_dot(depth=-1)


def test_fmu_blocks_say_fmi_version_and_kind(tmp_path):
    lag = pythonfmu_fmu("Lag", tmp_path)
    lag3 = c_fmu("lag3", tmp_path)
    from fmus import FMUBlock

    d = Diagram("fmus")
    d.add(u=Constant([1.0]), cs=FMUBlock(lag, period=0.01), k=Gain(2.0, n=1),
          u2=Constant([1.0, 2.0]), me=FMUBlock(lag3, mode="me"))
    d.connect("u.y", "cs.u")
    d.connect("cs.y", "k.u")
    d.connect("u2.y", "me.u")
    got = assert_complete(d)
    assert "FMU · FMI 2.0 co-simulation" in got["labels"]["cs"]
    assert "FMU · FMI 3.0 model exchange" in got["labels"]["me"]
    assert 'BORDER="3"' in got["labels"]["cs"] and "FMU" not in got["labels"]["k"]


def _loop_diagram() -> Diagram:
    d = Diagram("looped")
    inner = Diagram("inner")
    inner.add(g=Gain(0.5, n=1), s=Sum("++"))
    inner.connect("g.y", "s.u2")
    inner.expose_input("x", "s.u1")
    inner.expose_input("fb", "g.u")
    inner.expose_output("y", "s.y")
    d.add(c=Constant([1.0]), inner=inner, h=Gain(2.0, n=1), z=UnitDelay(1, period=0.1))
    d.connect("c.y", "inner.x")
    d.connect("inner.y", "h.u")
    d.connect("h.y", "inner.fb")
    d.connect("h.y", "z.u")
    return d


def test_an_algebraic_loop_error_carries_the_loop_and_draws_it():
    d = _loop_diagram()
    with pytest.raises(AlgebraicLoopError) as info:
        d.flatten()
    err = info.value
    loop = {("inner.s.y", "h.u"), ("h.y", "inner.g.u"), ("inner.g.y", "inner.s.u2")}
    assert set(err.loop) == loop and len(err.loop) == 3
    alone = parsed(err.dot)
    assert alone["blocks"] == Counter(["h", "inner.g", "inner.s"])
    assert alone["edges"] == Counter(loop) and alone["hot"] == loop
    assert loop_dot(err) == err.dot
    whole = parsed(d.to_dot(highlight=err))  # the diagram cannot be flattened: drawn anyway
    assert set(whole["blocks"]) == {"c", "inner.g", "inner.s", "h", "z"}
    assert whole["hot"] == loop
    assert len(whole["edges"]) == 5 and max(whole["edges"].values()) == 1
    assert 'COLOR="#cc0000"' in whole["labels"]["h"]
    assert 'COLOR="#cc0000"' not in whole["labels"]["z"]
    collapsed = parsed(d.to_dot(depth=0, highlight=err))
    assert 'COLOR="#cc0000"' in collapsed["labels"]["inner"]
    assert collapsed["hot"] == {("inner.y", "h.u"), ("h.y", "inner.fb")}


@needs_dot
def test_draw_writes_svg_png_pdf_and_a_highlighted_loop(tmp_path, section7):
    for fmt, magic in (("svg", b"<"), ("png", b"\x89PNG"), ("pdf", b"%PDF")):
        path = section7.draw(tmp_path / f"d.{fmt}")
        assert path.read_bytes().startswith(magic)
    svg = (tmp_path / "d.svg").read_text()
    assert "Generated by graphviz" not in svg and "DOT sha256" in svg
    d = _loop_diagram()
    with pytest.raises(AlgebraicLoopError) as info:
        d.flatten()
    text = d.draw(tmp_path / "loop.svg", highlight=info.value).read_text()
    assert text.count('stroke="#cc0000"') >= 3
    with pytest.raises(ValueError, match="svg"):
        section7.draw(tmp_path / "d.gif")
    bundle = section7._repr_mimebundle_()
    assert "<svg" in bundle["image/svg+xml"] and "pca.law" in bundle["image/svg+xml"]


def test_without_graphviz_to_dot_works_and_draw_says_what_to_install(monkeypatch, tmp_path):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    d = _loop_diagram()
    assert d.to_dot().startswith('digraph "diagram looped"')
    with pytest.raises(GraphvizNotFoundError, match="apt-get install graphviz"):
        d.draw(tmp_path / "x.svg")
    assert not (tmp_path / "x.svg").exists()
    bundle = d._repr_mimebundle_()
    assert set(bundle) == {"text/plain"} and "digraph" in bundle["text/plain"]


def test_smcosim_draw(tmp_path, section7, capsys):
    from diagrams.cli import main

    assert main(["draw", "--out", str(tmp_path / "s7.dot")]) == 0
    assert (tmp_path / "s7.dot").read_text(encoding="utf-8") == section7.to_dot()
    assert main(["draw", "--depth", "0", "--out", str(tmp_path / "s7.dot")]) == 0
    assert (tmp_path / "s7.dot").read_text(encoding="utf-8") == section7.to_dot(depth=0)
    assert main(["draw", "--out", str(tmp_path / "s7.gif")]) == 2
    assert ".svg, .png, .pdf or .dot" in capsys.readouterr().err
    if shutil.which("dot"):
        assert main(["draw", "--case", "panda", "--out", str(tmp_path / "p.svg")]) == 0
        assert "tau [7] N m" in (tmp_path / "p.svg").read_text()  # the Panda's 7 joints
    assert main(["draw", "--case", "nope", "--out", str(tmp_path / "n.dot")]) == 2
    assert "nope" in capsys.readouterr().err and not (tmp_path / "n.dot").exists()
