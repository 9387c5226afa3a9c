"""KinematicGraph online editing: remove_last_link and reparent."""

import pytest

from cuik.kinematics import KinematicGraph, link


def L(name):
    return link(("Tx", f"{name}.x"), ("Ty", f"{name}.y"), ("Rz", f"{name}.t"))


def chain_graph():
    g = KinematicGraph("1")
    g.add_link("1", "2", L("o2"))
    g.add_link("1", "@a", L("a1"))
    g.add_link("2", "3", L("o3"))
    return g


def test_remove_last_link_undoes_a_cycle():
    g = chain_graph()
    before = (list(g.edges), dict(g.parent), dict(g.depth), list(g.cycles), list(g.frames))
    closed = g.add_link("3", "@a", L("a3"))
    assert len(closed) == 1 and len(g.cycles) == 1
    edge = g.remove_last_link()
    assert edge.name == "3->@a" and edge.link == L("a3")
    assert (list(g.edges), dict(g.parent), dict(g.depth), list(g.cycles), list(g.frames)) == before


def test_remove_last_link_undoes_a_new_frame():
    g = chain_graph()
    g.add_link("3", "@b", L("b3"))
    assert g.depth["@b"] == 3
    g.remove_last_link()
    assert "@b" not in g.depth and "@b" not in g.parent and "@b" not in g.frames
    # and the graph goes on as if the link had never been made
    assert g.add_link("3", "@b", L("b3")) == [] and g.depth["@b"] == 3


def test_remove_last_link_refuses_what_it_cannot_undo():
    with pytest.raises(ValueError):
        KinematicGraph("1").remove_last_link()
    g = chain_graph()
    g.add_link("3", "@a", L("a3"))
    g.reparent("3", "@a", 3)           # the last link is now the tree edge of 3
    with pytest.raises(ValueError):
        g.remove_last_link()


def test_reparent_moves_a_frame_up_and_its_subtree_with_it():
    g = chain_graph()
    g.add_link("3", "4", L("o4"))
    g.add_link("3", "@a", L("a3"))     # closes 1 -> 2 -> 3 -> @a <- 1
    assert g.depth["3"] == 2 and g.depth["4"] == 3
    g.reparent("3", "@a", 4)
    assert g.parent["3"] == ("@a", 4)
    assert g.depth["3"] == 2 and g.depth["4"] == 3   # @a is at depth 1: no change
    g.add_link("4", "@c", L("c4"))
    g.add_link("1", "5", L("o5"))
    g.add_link("5", "4", L("x"))       # 5 (depth 1) -> 4
    g.reparent("4", "5", 7)
    assert g.depth["4"] == 2 and g.depth["@c"] == 3
    # the tree paths follow the new parents
    assert [e for e, _ in g.path_from_root("@c")] == [6, 7, 5]
    # a cycle closed after the reparenting goes through the new tree
    (cycle,) = g.add_link("2", "@c", L("c2"))
    frames = {g.edges[e].source for e, _ in cycle.steps} | {g.edges[e].target for e, _ in cycle.steps}
    assert frames == {"1", "2", "5", "4", "@c"}


def test_reparent_rejects_bad_requests():
    g = chain_graph()
    g.add_link("3", "@a", L("a3"))
    with pytest.raises(ValueError):
        g.reparent("1", "2", 0)        # the root
    with pytest.raises(ValueError):
        g.reparent("3", "2", 3)        # link 3 joins 3 and @a, not 2
    with pytest.raises(ValueError):
        g.reparent("3", "@zz", 3)      # unknown frame
    with pytest.raises(ValueError):
        g.reparent("2", "3", 2)        # 3 hangs below 2
